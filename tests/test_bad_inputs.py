"""Every class of bad input: one line on stderr, exit status 2, no traceback, nothing damaged.

Each case runs the real command line (``python -m fusion_arch``) against a job folder that already
holds a complete job; after the refused command the folder's files are byte for byte the same.
The README's table of bad inputs lists the same cases.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
from cli_support import fusion_arch

from fusion_arch.log import SensorLog


def _digest(folder: Path) -> dict[str, str]:
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and ".hydra" not in p.parts and p.name != "job.log"
    }


@pytest.fixture(scope="module")
def done_job(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with a complete job in it (results, meta, series)."""
    folder = tmp_path_factory.mktemp("done")
    proc = fusion_arch(
        "scheme=dead_reckoning", "mc.runs=2", f"output.dir={folder}", f"hydra.run.dir={folder}"
    )
    assert proc.returncode == 0, proc.stderr
    assert (folder / "meta.json").is_file()
    return folder


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory: pytest.TempPathFactory, repo_root: Path) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("bad")
    (folder / "a_file").write_text("not a folder")
    existing = folder / "existing.npz"
    existing.write_bytes(b"precious")
    object_log = folder / "objects.npz"
    np.savez(object_log, header=np.array([{"format": "x"}], dtype=object))
    bag = repo_root / "datasets" / "real" / "jackal_test2" / "jackal_test2.bag"
    truncated = folder / "truncated.bag"
    truncated.write_bytes(bag.read_bytes()[:20000])
    return {
        "file": folder / "a_file",
        "existing": existing,
        "objects": object_log,
        "truncated": truncated,
    }


#: (case, overrides, expected message); {file}, {existing}, … are replaced by bad_files paths.
CASES = [
    ("runs-text", ["mc.runs=abc"], "mc.runs must be a whole number of Monte Carlo runs from 1 to 1000000, got 'abc'"),
    ("runs-fraction", ["mc.runs=1.5"], "mc.runs must be a whole number of Monte Carlo runs from 1 to 1000000, got 1.5"),
    ("runs-huge", ["mc.runs=1e9"], "mc.runs must be a whole number of Monte Carlo runs from 1 to 1000000, got 1000000000.0"),
    ("runs-zero", ["mc.runs=0"], "mc.runs must be a whole number of Monte Carlo runs from 1 to 1000000, got 0"),
    ("runs-bool", ["mc.runs=true"], "mc.runs must be a whole number of Monte Carlo runs from 1 to 1000000, got True"),
    ("seed-negative", ["mc.seed=-1"], "mc.seed must be a whole number of seed from 0 to"),
    ("rate-below-1", ["filter.rate_hz=0.5"], "filter.rate_hz=0.5 is below 1 Hz; allowed: 1 Hz up to the sensor rate"),
    ("rate-not-dividing", ["filter.rate_hz=30"], "filter.rate_hz=30 does not divide the 100 Hz navigation rate of sensors=mems_2012 (encoders)"),
    ("rate-too-high", ["filter.rate_hz=200"], "filter.rate_hz=200 exceeds the 100 Hz navigation rate"),
    ("backend", ["filter.backend=cuda"], "filter.backend='cuda' is not allowed; allowed: numpy, filterpy"),
    ("compiled-loop", ["filter.compiled_loop=maybe"], "filter.compiled_loop must be true or false, got 'maybe'"),
    ("trajectories", ["output.trajectories=foo"], "output.trajectories='foo' is not allowed; allowed: null, tum"),
    ("unwritable-dir", ["output.dir={file}/sub"], "is not a writable folder (Not a directory); allowed: a folder you can write"),
    ("existing-log", ["task=simulate", "output.log={existing}"], "exists; allowed: a new file name, or output.overwrite=true to replace it"),
    ("simulate-too-big", ["task=simulate", "mc.runs=1000000", "job.memory_budget_gb=4"], "mc.runs=1000000 needs about 455.8 GiB for one saved log, more than the memory budget of 4.0 GiB"),
    ("unknown-task", ["task=train"], "task='train' is not allowed; allowed: compare, simulate"),
    ("unknown-option", ["scheme=kalman_magic"], "scheme=kalman_magic is not an option of scheme; allowed: dead_reckoning, direct_filter"),
    ("unknown-key", ["mc.rnus=3"], "Could not override 'mc.rnus'"),
    ("gate-range", ["gating.field_strength_tolerance=-1"], "gating: gating.field_strength_tolerance must be a positive fraction"),
    ("plausibility-stream", ["+plausibility.limits.lidar.max=3"], "plausibility.limits.lidar: unknown stream; allowed: encoders"),
    ("fault-kind", ["faults=gyro_spike", "faults.events.0.kind=melt"], "faults.events[0].kind='melt'; allowed: stuck, spike"),
    ("threads", ["job.threads=0"], "job.threads must be a whole number of threads from 1 to 4096, got 0"),
    ("budget", ["job.memory_budget_gb=-2"], "job.memory_budget_gb must be a positive number of gigabytes, got -2"),
    ("object-arrays", ["dataset=sensorlog", "dataset.path={objects}"], "not a fusion_arch SensorLog (Object arrays cannot be loaded when allow_pickle=False)"),
    ("missing-dataset-path", ["dataset=sensorlog"], "dataset.path is required by this dataset; allowed: dataset.path=<value>"),
    ("truncated-bag", ["dataset=jackal_test2", "dataset.path={truncated}"], "truncated.bag: not a readable ROS 1 or ROS 2 bag (Bag index looks damaged"),
]  # fmt: skip


#: Checked in-process (the command line turns every UserError into its one line the same way).
IN_PROCESS = {
    "runs-zero",
    "runs-bool",
    "seed-negative",
    "rate-too-high",
    "backend",
    "compiled-loop",
    "unknown-task",
    "gate-range",
    "plausibility-stream",
    "fault-kind",
    "threads",
    "budget",
    "missing-dataset-path",
    "simulate-too-big",
}
CLI_CASES = [c for c in CASES if c[0] not in IN_PROCESS]
RUN_CASES = [c for c in CASES if c[0] in IN_PROCESS]


@pytest.mark.parametrize(("case", "overrides", "message"), CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_bad_input_is_one_line_exit_2_and_damages_nothing(
    done_job: Path, bad_files: dict[str, Path], case: str, overrides: list[str], message: str
) -> None:
    before = _digest(done_job)
    existing = bad_files["existing"].read_bytes()
    args = [o.format(**bad_files) for o in overrides]
    if not any(a.startswith("output.dir=") for a in args):
        args.append(f"output.dir={done_job}")
    proc = fusion_arch(*args, f"hydra.run.dir={done_job}")
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("fusion-arch: error: ")
    assert message in lines[0]
    assert "Traceback" not in proc.stderr + proc.stdout
    assert _digest(done_job) == before
    assert bad_files["existing"].read_bytes() == existing


@pytest.mark.parametrize(("case", "overrides", "message"), RUN_CASES, ids=[c[0] for c in RUN_CASES])
def test_bad_value_is_a_one_line_user_error_before_any_work(
    done_job: Path, case: str, overrides: list[str], message: str
) -> None:
    from hydra import compose, initialize_config_module

    from fusion_arch.errors import UserError
    from fusion_arch.experiment import run
    from fusion_arch.paths import CONFIG_MODULE

    before = _digest(done_job)
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        cfg = compose(config_name="config", overrides=[*overrides, f"output.dir={done_job}"])
    with pytest.raises(UserError) as info:
        run(cfg)
    text = str(info.value)
    assert "\n" not in text and message in text
    assert _digest(done_job) == before


def test_debug_flag_shows_the_traceback(done_job: Path) -> None:
    proc = fusion_arch("mc.runs=abc", "debug=true", f"hydra.run.dir={done_job / 'dbg'}")
    assert proc.returncode != 0
    assert "Traceback" in proc.stderr and "ConfigError" in proc.stderr


def test_simulate_refuses_then_overwrites_when_asked(tmp_path: Path) -> None:
    path = tmp_path / "log.npz"
    first = fusion_arch("task=simulate", f"output.log={path}", f"hydra.run.dir={tmp_path}")
    assert first.returncode == 0, first.stderr
    again = fusion_arch("task=simulate", f"output.log={path}", f"hydra.run.dir={tmp_path}")
    assert again.returncode == 2 and "exists" in again.stderr
    forced = fusion_arch(
        "task=simulate", "mc.runs=2", f"output.log={path}", "output.overwrite=true",
        f"hydra.run.dir={tmp_path}",
    )  # fmt: skip
    assert forced.returncode == 0, forced.stderr
    assert SensorLog.load(path).runs == 2


def test_every_study_runs_on_the_basic_launcher() -> None:
    """The studies no longer set joblib's n_jobs, so hydra/launcher=basic composes with each."""
    from hydra import compose, initialize_config_module

    from fusion_arch.paths import CONFIG_MODULE, config_dir

    for study in sorted(p.stem for p in (config_dir() / "experiment").glob("*.yaml")):
        with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
            cfg = compose(
                config_name="config",
                overrides=[f"experiment={study}", "hydra/launcher=basic"],
                return_hydra_config=True,
            )
        assert "BasicLauncher" in cfg.hydra.launcher._target_, study
