"""The Hydra app: composed through hydra.compose, every group option instantiates, errors are one line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_module
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Glob
from omegaconf import OmegaConf

from fusion_arch.errors import ConfigError
from fusion_arch.experiment import instantiate_components, run
from fusion_arch.log import SensorLog
from fusion_arch.paths import CONFIG_MODULE, config_dir

GROUPS = ("scenario", "sensors", "gating", "scheme")


def _options(group: str) -> list[str]:
    return sorted(p.stem for p in (config_dir() / group).glob("*.yaml"))


def _compose(overrides: list[str]):
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        return compose(config_name="config", overrides=overrides)


@pytest.mark.parametrize(("group", "option"), [(g, o) for g in GROUPS for o in _options(g)])
def test_every_group_option_instantiates(group: str, option: str) -> None:
    from hydra.utils import instantiate

    cfg = _compose([f"{group}={option}"])
    components = instantiate_components(cfg)
    obj = components.scheme if group == "scheme" else instantiate(cfg[group])
    assert getattr(obj, "name", option) == option


def test_run_simulates_and_saves(tmp_path: Path) -> None:
    cfg = _compose(
        ["task=simulate", "mc.runs=2", "mc.seed=3", f"output.log={tmp_path / 'log.npz'}"]
    )
    result = run(cfg)
    log = SensorLog.load(result["log_path"])
    assert log.runs == 2 and log.meta["seed"] == 3 and log.meta["scenario"] == "paper_corridor"
    np.testing.assert_array_equal(log.streams["gyro"].values, result["log"].streams["gyro"].values)


def test_a_saved_simulation_keeps_its_grade_as_the_sensors_key(tmp_path: Path) -> None:
    """A loaded log whose meta names the grade that drew it (a saved simulation) is reported
    under that grade, whatever the tuning; only a log no grade drew is ``recorded``."""
    path = tmp_path / "log.npz"
    run(
        _compose(
            ["task=simulate", "mc.runs=1", "sensors=mems_2012_white_encoders", f"output.log={path}"]
        )
    )
    base = ["dataset=sensorlog", f"dataset.path={path}", "scheme=dead_reckoning", "output.dir=null"]
    identified = run(_compose([*base, "tuning=identified"]))
    matched = run(_compose([*base, "tuning=matched"]))
    assert set(identified["results"]["sensors"]) == {"mems_2012_white_encoders"}
    assert set(matched["results"]["sensors"]) == {"mems_2012"}  # the grade the filter assumes


def test_instantiate_components_reports_bad_config_in_one_line() -> None:
    cfg = _compose(["scenario.truth_rate_hz=10"])
    with pytest.raises(ConfigError, match=r"^scenario: .*truth_rate_hz .*got 10$") as info:
        instantiate_components(cfg)
    assert "\n" not in str(info.value)


def test_cli_bad_input_is_one_line_and_nonzero(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "fusion_arch", "mc.runs=0", f"hydra.run.dir={tmp_path}"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "fusion-arch: error: mc.runs must be a whole number of Monte Carlo runs from 1 to 1000000,"
        " got 0"
    ]
    assert "Traceback" not in proc.stderr + proc.stdout


def test_compare_job_writes_results_meta_and_series(tmp_path: Path) -> None:
    import json

    from fusion_arch.results import CONFIG_KEYS

    cfg = _compose(
        ["mc.runs=3", "filter.rate_hz=5", f"output.dir={tmp_path}", "output.trajectories=tum"]
    )
    result = run(cfg)
    table = pd.read_parquet(tmp_path / "results.parquet")
    assert list(table.columns[: len(CONFIG_KEYS)]) == list(CONFIG_KEYS)
    assert table["run"].tolist() == [0, 1, 2] and set(table["scheme"]) == {"indirect_feedback"}
    assert table["filter_rate_hz"].unique().tolist() == [5.0]
    for column in (
        "final_err_m",
        "final_err_along_m",
        "final_err_cross_m",
        "ate_rmse_m",
        "nees_pose_mean",
        "param_err_b_gyro",
        "compass_precision",
        "cpu_s_per_sim_s",
        "flops_per_sim_s",
        "diverged",
    ):
        assert column in table.columns, column
    pd.testing.assert_frame_equal(
        table, result["results"].reset_index(drop=True), check_dtype=False
    )
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta["config"]["scheme"]["name"] == "indirect_feedback" and meta["runs"] == 3
    assert {"numpy", "filterpy", "hydra-core"} <= set(meta["versions"])
    with np.load(tmp_path / "series.npz") as series:
        assert series["est_pose"].shape[1] == 3 and series["nees_mean"].ndim == 1
    assert len(list((tmp_path / "trajectories").glob("*.tum"))) == 6
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], (
        "temporary files left behind"
    )


def test_cli_unknown_option_is_one_line(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "fusion_arch", "scheme=kalman_magic", f"hydra.run.dir={tmp_path}"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode != 0 and "Traceback" not in proc.stderr
    assert "kalman_magic" in proc.stderr


def _swept_options(group: str, values: str) -> list[str]:
    """The options a sweep of ``group`` over ``values`` runs (lists, ranges and glob(…))."""
    override = OverridesParser.create().parse_override(f"{group}={values}")
    value = override.value()
    if isinstance(value, Glob):
        chosen = value.filter(_options(group))
        assert chosen, f"{group}={values} selects no option"
        return chosen
    return [str(v) for v in override.sweep_string_iterator()]


def test_the_paper_study_runs_every_scheme() -> None:
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        cfg = compose(
            config_name="config",
            overrides=["experiment=paper_reproduction"],
            return_hydra_config=True,
        )
    assert _swept_options("scheme", str(cfg.hydra.sweeper.params.scheme)) == _options("scheme")


@pytest.mark.parametrize("study", _options("experiment"))
def test_every_study_composes_and_sweeps_existing_options(study: str) -> None:
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        cfg = compose(
            config_name="config", overrides=[f"experiment={study}"], return_hydra_config=True
        )
    assert cfg.hydra.mode.name == "MULTIRUN"
    params = cfg.hydra.sweeper.params
    assert params, "a study sweeps something"
    for key, values in params.items():
        group = str(key)
        if group in GROUPS or (config_dir() / group).is_dir():  # a config group (real_log, …)
            for option in _swept_options(group, str(values)):
                assert option in _options(group), f"{study}: {group}={option} has no YAML"
        else:
            assert OmegaConf.select(cfg, group) is not None, f"{study}: {group} is not a config key"


def test_compare_job_on_a_recorded_log_scores_against_its_reference(
    tmp_path: Path, real_datasets
) -> None:
    cfg = _compose(
        [
            "dataset=librsf_indoor_uwb",
            "scheme=dead_reckoning",
            "gating=none",
            "filter.rate_hz=5",
            f"output.dir={tmp_path}",
        ]
    )
    run(cfg)
    table = pd.read_parquet(tmp_path / "results.parquet")
    assert table["scenario"].tolist() == ["librsf_indoor_uwb"] and len(table) == 1
    assert 0.1 < table["final_err_m"].iloc[0] < 5.0 and np.isfinite(table["ate_rmse_m"].iloc[0])
    assert table["nees_pose_mean"].isna().all()
    meta = __import__("json").loads((tmp_path / "meta.json").read_text())
    assert meta["alignment"]["method"] == "none"  # ground truth in the odometry frame: auto
    with np.load(tmp_path / "series.npz") as series:  # the report's reference figures
        assert series["ref_position"].shape[1] == 2 and series["ref_error_m"].size > 100
        assert str(series["alignment_method"]) == "none"


def test_a_renamed_scheme_runs_and_carries_its_new_name(tmp_path: Path) -> None:
    """Nothing downstream is keyed by a scheme's name: a variant is a new name on the same YAML."""
    cfg = _compose(
        [
            "scheme=indirect_feedback",
            "scheme.name=my_variant",
            "mc.runs=2",
            f"output.dir={tmp_path}",
        ]
    )
    run(cfg)
    table = pd.read_parquet(tmp_path / "results.parquet")
    assert table["scheme"].tolist() == ["my_variant", "my_variant"]
    assert (table["flops_per_sim_s"] > 0).all()


def test_a_diverged_run_is_flagged_and_the_job_warns(tmp_path: Path, caplog) -> None:
    """The Jackal bag with the 2012 simulation grade's noise figures: the feedback filter's
    innovations leave their band and its scale estimates reach their physical bounds (clipped and
    counted), so the run is flagged and the job says so (issue 9: it used to stay silent); a
    healthy job does not warn, and none of its estimates touches a bound."""
    caplog.set_level("WARNING", logger="fusion_arch")
    jackal = ["dataset=jackal_test2", "scheme=indirect_feedback", "filter.rate_hz=10"]
    table = run(_compose([*jackal, f"output.dir={tmp_path / 'jackal'}"]))["results"]
    assert table["diverged"].all() and "NIS > 25 per dof" in table["diverged_reason"][0]
    assert (table["parameter_bound_hits"] > 0).all()
    warned = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert any("1 of 1 run(s) diverged (" in m for m in warned), warned
    caplog.clear()
    healthy = run(_compose(["mc.runs=2", f"output.dir={tmp_path / 'corridor'}"]))["results"]
    assert not healthy["diverged"].any()
    assert (healthy["parameter_bound_hits"] == 0).all()
    assert not [r for r in caplog.records if r.levelname == "WARNING"]


def test_a_simulation_scored_against_its_simulated_gps(tmp_path: Path) -> None:
    """metrics.against=reference: each run against its own GPS track, SE(2)-aligned as a recorded
    log's GPS is; truth-only metrics are NaN, and the scheme's estimate is the same either way."""
    base = [
        "scenario=umbmark_ccw",
        "sensors=ugv_wheel_controller_ahrs",
        "gating=chi2",
        "scheme=odometry_gyro",
        "mc.runs=2",
    ]
    gps = run(_compose([*base, "metrics.against=reference", f"output.dir={tmp_path / 'gps'}"]))
    truth = run(_compose([*base, f"output.dir={tmp_path / 'truth'}"]))
    assert gps["alignment"]["method"] == "se2"
    np.testing.assert_array_equal(gps["estimate"].pose, truth["estimate"].pose)
    table = gps["results"]
    assert np.all(np.isfinite(table["ate_rmse_m"])) and table["nees_pose_mean"].isna().all()
    assert not np.allclose(table["ate_rmse_m"], truth["results"]["ate_rmse_m"])
    meta = __import__("json").loads((tmp_path / "gps" / "meta.json").read_text())
    assert meta["alignment"]["method"] == "se2"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["metrics.against=reference"], "sensors=mems_2012 has none"),
        (["metrics.against=gps"], "metrics.against must be one of truth, reference"),
    ],
)
def test_scoring_against_a_reference_the_grade_lacks_is_refused(
    args: list[str], message: str
) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "fusion_arch", *args, "mc.runs=1", "output.dir=null"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
