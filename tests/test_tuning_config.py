"""The tuning group (conf/tuning): matched is today's tuning exactly, scaled mis-tunes it, identified
reads a recorded log, task=identify writes an editable YAML that tuning=file reads back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from cli_support import fusion_arch
from hydra import compose, initialize_config_module

from fusion_arch.experiment import instantiate_components, run
from fusion_arch.identification import identify_tuning
from fusion_arch.paths import CONFIG_MODULE
from fusion_arch.simulation import simulate
from fusion_arch.tuning import (
    Tuning,
    TuningChoice,
    load_tuning,
    matched_tuning,
    save_tuning,
    tuning_document,
)


def _compose(overrides: list[str]):
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        return compose(config_name="config", overrides=overrides)


def _figures(tuning: Tuning) -> np.ndarray:
    return np.concatenate(
        [
            [
                tuning.encoder_speed_std,
                tuning.encoder_white_std,
                tuning.encoder_tick_m,
                tuning.gyro_noise_density,
                tuning.accel_noise_density,
                tuning.compass_std,
            ],
            tuning.prior_mean(1)[0],
            tuning.prior_std(),
            tuning.random_walk(),
        ]
    )


@pytest.mark.parametrize("sensors", ["mems_2012", "mems_modern", "ideal"])
def test_default_tuning_is_the_matched_tuning_exactly(sensors: str) -> None:
    components = instantiate_components(_compose([f"sensors={sensors}"]))
    expected = matched_tuning(components.sensors)
    assert components.scheme.tuning.name == expected.name
    assert np.array_equal(_figures(components.scheme.tuning), _figures(expected))


def test_matched_results_are_unchanged_by_the_group() -> None:
    """tuning=matched (the default) gives the results of a scheme built from matched_tuning."""
    from fusion_arch.experiment import instantiate_scheme

    cfg = _compose(["scheme=indirect_feedback", "mc.runs=3", "output.dir=null"])
    by_group = run(cfg)["results"]
    components = instantiate_components(cfg)
    direct = instantiate_scheme(
        cfg.scheme,
        components.filter_settings,
        components.gating,
        components.sensors,
        matched_tuning(components.sensors),
    )
    from fusion_arch.experiment import _keys
    from fusion_arch.pipeline import compare_simulated

    keys = _keys(cfg, components)
    output = compare_simulated(
        components.scenario,
        components.sensors,
        direct,
        keys,
        runs=3,
        seed=int(cfg.mc.seed),
        budget_bytes=2**31,
        faults=components.faults,
        plausibility=components.plausibility,
    )
    for column in ("final_err_m", "ate_rmse_m"):
        np.testing.assert_allclose(by_group[column], output.table[column], rtol=0, atol=1e-9)


@pytest.mark.parametrize(("option", "factor"), [("scaled_third", 1 / 3), ("scaled_x3", 3.0)])
def test_scaled_tunings_scale_every_white_noise_level(option: str, factor: float) -> None:
    components = instantiate_components(_compose([f"tuning={option}"]))
    matched = matched_tuning(components.sensors)
    tuning = components.scheme.tuning
    for figure in ("encoder_speed_std", "gyro_noise_density", "accel_noise_density", "compass_std"):
        assert getattr(tuning, figure) == pytest.approx(getattr(matched, figure) * factor)
    assert np.array_equal(tuning.prior_std(), matched.prior_std())
    assert np.array_equal(tuning.random_walk(), matched.random_walk())


def test_identified_on_a_simulation_identifies_every_run_from_itself() -> None:
    """As each recorded log is identified from itself: a run's streams, no truth, no reference.
    The components' tuning is run 0's; a 2-run job equals its two 1-run splits (each run then
    identified alone), and identifying matters (it is not the matched tuning)."""
    overrides = ["tuning=identified", "scenario=umbmark_ccw", "sensors=mems_2012_white_encoders"]
    components = instantiate_components(_compose([*overrides, "mc.runs=2"]))
    seed = int(_compose(overrides).mc.seed)
    log = simulate(components.scenario, components.sensors, runs=[0], seed=seed)
    expected = identify_tuning(log.without_truth(), components.tuning_choice.settings()).tuning
    assert tuning_document(components.scheme.tuning) == tuning_document(expected)
    assert tuning_document(expected) != tuning_document(matched_tuning(components.sensors))
    job = [*overrides, "scheme=indirect_feedback", "output.dir=null"]
    both = run(_compose([*job, "mc.runs=2"]))["results"]
    for r in (0, 1):
        alone = run(_compose([*job, "mc.runs=1", f"mc.first_run={r}"]))["results"]
        np.testing.assert_allclose(
            both.loc[both["run"] == r, "final_err_m"].to_numpy(),
            alone["final_err_m"].to_numpy(),
            rtol=0,
            atol=1e-9,
        )


def test_identified_tuning_comes_from_the_log(real_datasets: Path) -> None:
    components = instantiate_components(
        _compose(["tuning=identified", "dataset=librsf_indoor_uwb", "filter.rate_hz=1"])
    )
    tuning = components.scheme.tuning
    assert tuning.name == "identified"
    mems = matched_tuning(components.sensors)
    # the log's own wheel-speed noise, not mems_2012's tick model
    assert tuning.encoder_tick_m == 0.0 and mems.encoder_tick_m > 0
    assert tuning.encoder_speed_std != pytest.approx(mems.encoder_speed_std, rel=0.1)
    assert tuning.stream_noise("gyro") is None  # the log has no gyro


def test_tuning_yaml_round_trip(tmp_path: Path) -> None:
    components = instantiate_components(_compose(["sensors=mems_2012"]))
    original = matched_tuning(components.sensors)
    path = tmp_path / "t.yaml"
    save_tuning(original, path, {"note": "kept, not read"})
    back = load_tuning(path)
    assert back.name == original.name
    assert np.array_equal(_figures(back), _figures(original))
    assert set(back.noise) == set(original.noise)
    for stream, spec in original.noise.items():
        assert np.array_equal(back.noise[stream].per_sample_std, spec.per_sample_std)
        assert back.noise[stream].bias_correlation_time_s == spec.bias_correlation_time_s
    assert tuning_document(back) == tuning_document(original)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("format: other\n", "not a fusion_arch tuning file"),
        ("format: fusion_arch.tuning\nversion: 9\n", "version 9"),
        (
            "format: fusion_arch.tuning\nversion: 1\nnoise:\n  gyro: {sample_period_s: 0.01}\n",
            "missing keys ['per_sample_std']",
        ),
        (
            "format: fusion_arch.tuning\nversion: 1\nnoise:\n  gyro:"
            " {sample_period_s: 0.01, per_sample_std: [-1]}\n",
            "finite and ≥ 0",
        ),
        (
            "format: fusion_arch.tuning\nversion: 1\npriors:\n  s_wheel: {mean: 0, std: 1}\n",
            "unknown parameters",
        ),
        ("a: [\n", "not YAML"),
    ],
)
def test_bad_tuning_files_are_refused_in_one_line(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")) as info:
        load_tuning(path)
    assert "\n" not in str(info.value)


def test_choice_refuses_bad_settings() -> None:
    with pytest.raises(ValueError, match=r"tuning\.kind"):
        TuningChoice(kind="guessed")
    with pytest.raises(ValueError, match="noise_factor"):
        TuningChoice(noise_factor=0.0)
    with pytest.raises(ValueError, match=r"tuning\.path"):
        TuningChoice(kind="file")


def test_identify_task_writes_a_tuning_that_file_reads_back(
    tmp_path: Path, real_datasets: Path
) -> None:
    path = tmp_path / "librsf.yaml"
    proc = fusion_arch("task=identify", "dataset=librsf_indoor_uwb", f"output.tuning={path}")
    assert proc.returncode == 0, proc.stderr
    assert path.is_file() and "encoder_speed_std_m_per_s" in proc.stdout
    base = ["dataset=librsf_indoor_uwb", "scheme=direct_filter", "filter.rate_hz=1"]
    from_file = run(_compose([*base, "tuning=file", f"tuning.path={path}", "output.dir=null"]))
    identified = run(_compose([*base, "tuning=identified", "output.dir=null"]))
    for column in ("final_err_m", "ate_rmse_m"):
        np.testing.assert_allclose(
            from_file["results"][column], identified["results"][column], rtol=0, atol=1e-9
        )
    # no grade drew a recorded log's readings: its results say so, unless the tuning is a grade's
    matched = run(_compose([*base, "tuning=matched", "output.dir=null"]))
    assert set(identified["results"]["sensors"]) == {"recorded"}
    assert set(from_file["results"]["sensors"]) == {"recorded"}
    assert set(matched["results"]["sensors"]) == {"mems_2012"}
    # refused without overwrite, like output.log
    again = fusion_arch("task=identify", "dataset=librsf_indoor_uwb", f"output.tuning={path}")
    assert again.returncode == 2 and "output.tuning" in again.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["tuning=file"], "tuning.path is required"),
        (["tuning=file", "tuning.path=/nonexistent/t.yaml"], "cannot read"),
        (
            ["tuning=identified", "tuning.identification.min_stationary_s=-1"],
            "min_stationary_s must be a positive number",
        ),
        (["task=identify"], "task=identify"),
        (["tuning=matched", "tuning.noise_factor=-2"], "noise_factor"),
    ],
)
def test_bad_tuning_input_is_one_line_exit_2(args: list[str], message: str) -> None:
    proc = fusion_arch(*args, "mc.runs=1")
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fusion-arch: error: "), proc.stderr
    assert message in lines[0]
