"""Sweeps that lose nothing: a failing job fails alone, a rerun resumes, a killed sweep leaves no
worker behind and resumes to the uninterrupted sweep's results row for row."""

from __future__ import annotations

import importlib
import json
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pandas as pd
import pytest

from fusion_arch.reporting.aggregate import load_sweep

TIMING = ["cpu_s_per_sim_s", "batch_cpu_s_per_sim_s"]


def _env(token: str | None = None) -> dict[str, str]:
    env = {**os.environ, "CI": "1"}
    if token:
        env["FUSION_ARCH_TEST_TOKEN"] = token
    return env


def sweep(folder: Path, *overrides: str, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "fusion_arch", "-m", *overrides, f"hydra.sweep.dir={folder}"],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=_env(),
    )


def _results(folder: Path) -> pd.DataFrame:
    tables = [pd.read_parquet(p) for p in folder.glob("*/results.parquet")]
    frame = pd.concat(tables, ignore_index=True).drop(columns=TIMING)
    return frame.sort_values(["scheme", "filter_rate_hz", "run"]).reset_index(drop=True)


def _snapshot(folder: Path) -> dict[str, tuple[int, bytes]]:
    return {
        p.relative_to(folder).as_posix(): (p.stat().st_mtime_ns, p.read_bytes())
        for p in sorted(folder.glob("*/*"))
        if p.is_file() and p.name in ("results.parquet", "meta.json", "error.json", "series.npz")
    }


FAILING = ["scheme=dead_reckoning", "filter.rate_hz=5,3,10", "mc.runs=2", "hydra/launcher=basic"]


def test_one_impossible_job_fails_alone_and_a_rerun_resumes(tmp_path: Path) -> None:
    folder = tmp_path / "sweep"
    first = sweep(folder, *FAILING)
    assert first.returncode == 1, first.stderr
    last = first.stderr.strip().splitlines()[-1]
    assert last.startswith(
        "fusion-arch: error: 2 of 3 jobs complete; 1 failed: 1 (scheme=dead_reckoning"
        " filter.rate_hz=3 mc.runs=2) — job 1: filter.rate_hz=3 does not divide the 100 Hz"
    ), last
    assert last.endswith(f"see {folder / '1' / 'error.json'}")
    assert "Traceback" not in first.stderr
    for job in ("0", "2"):
        assert (folder / job / "meta.json").is_file() and not (folder / job / "error.json").exists()
    error = json.loads((folder / "1" / "error.json").read_text())
    assert error["error"] == "ConfigError" and error["user_error"] and error["traceback"] is None
    assert error["job"]["num"] == 1 and "filter.rate_hz=3" in error["job"]["overrides"]
    for job in ("0", "1", "2"):  # every job its own non-empty log
        assert (folder / job / "job.log").stat().st_size > 0
    manifest = json.loads((folder / "sweep.json").read_text())
    assert [j["num"] for j in manifest["jobs"]] == [0, 1, 2]

    before = _snapshot(folder)
    rows = _results(folder)
    again = sweep(folder, *FAILING)
    assert again.returncode == 1
    after = _snapshot(folder)
    for job in ("0/results.parquet", "0/meta.json", "2/results.parquet", "2/meta.json"):
        assert after[job] == before[job], f"{job} was redone"
    assert "complete in" in (folder / "0" / "job.log").read_text()  # "…, skipped"
    pd.testing.assert_frame_equal(_results(folder), rows)  # no duplicated rows

    other = sweep(folder, "scheme=dead_reckoning", "filter.rate_hz=5,10", "hydra/launcher=basic")
    assert other.returncode == 2
    assert other.stderr.strip().splitlines() == [
        f"fusion-arch: error: hydra.sweep.dir={folder} holds a different sweep (3 jobs:"
        " scheme=dead_reckoning filter.rate_hz=5,3,10 mc.runs=2); allowed:"
        " a new folder, the same sweep (to resume it), or output.overwrite=true to replace it"
    ]
    assert _snapshot(folder) == after
    replaced = sweep(
        folder, "scheme=dead_reckoning", "filter.rate_hz=5,10", "hydra/launcher=basic",
        "output.overwrite=true",
    )  # fmt: skip
    assert replaced.returncode == 0, replaced.stderr
    assert sorted(p.name for p in folder.iterdir() if p.is_dir()) == ["0", "1"]
    assert set(_results(folder)["filter_rate_hz"]) == {5.0, 10.0}


def test_a_sweep_of_a_bug_keeps_its_traceback_in_the_marker(tmp_path: Path) -> None:
    """A job whose scheme target is not a scheme at all: a config error, still one line."""
    folder = tmp_path / "sweep"
    done = sweep(
        folder, "scheme=dead_reckoning", "scheme._target_=builtins.dict", "mc.runs=1",
        "hydra/launcher=basic",
    )  # fmt: skip
    assert done.returncode == 1
    error = json.loads((folder / "0" / "error.json").read_text())
    assert error["error"] == "ConfigError" and "is not a fusion_arch Scheme" in error["message"]


def _workers(token: str) -> list[int]:
    """PIDs of live processes started with this test's token in their environment."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            environ = (entry / "environ").read_bytes()
            state = (entry / "stat").read_text().split()[2]
        except OSError:
            continue
        if f"FUSION_ARCH_TEST_TOKEN={token}".encode() in environ and state != "Z":
            pids.append(int(entry.name))
    return pids


#: 8 jobs, the first the quickest: the sweep is interrupted once that one is complete, and the
#: others take long enough that a loaded machine cannot finish them all in the meantime.
KILLED = [
    "scheme=dead_reckoning,direct_filter,indirect_feedback,indirect_feedforward",
    "filter.rate_hz=10,50",
    "mc.runs=10",
    "hydra/launcher=joblib",
    "hydra.launcher.n_jobs=2",
]


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory: pytest.TempPathFactory) -> pd.DataFrame:
    folder = tmp_path_factory.mktemp("uninterrupted") / "sweep"
    done = sweep(folder, *KILLED)
    assert done.returncode == 0, done.stderr
    return _results(folder)


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT], ids=["SIGKILL", "SIGINT"])
def test_killed_sweep_leaves_no_worker_and_resumes_to_the_same_rows(
    tmp_path: Path, uninterrupted: pd.DataFrame, sig: signal.Signals
) -> None:
    folder = tmp_path / "sweep"
    token = uuid.uuid4().hex
    proc = subprocess.Popen(
        [sys.executable, "-m", "fusion_arch", "-m", *KILLED, f"hydra.sweep.dir={folder}"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=_env(token),
        # a test run in the background inherits SIGINT ignored; the sweep gets it as from a terminal
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 300
    while not list(folder.glob("*/meta.json")) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep ended before it could be interrupted"
    proc.send_signal(sig)
    assert len(list(folder.glob("*/meta.json"))) < 8, "every job finished before the signal"
    proc.wait(timeout=120)
    deadline = time.monotonic() + 20
    while _workers(token) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert _workers(token) == [], "worker processes outlived the sweep"
    interrupted = load_sweep(folder)
    assert interrupted.expected_jobs == 8 and len(interrupted.jobs) < 8
    report = subprocess.run(
        [sys.executable, "-m", "fusion_arch.reporting.cli", str(folder), "--out",
         str(tmp_path / "report"), "--strict"],
        capture_output=True, text=True, timeout=300, env=_env(),
    )  # fmt: skip
    assert report.returncode == 1
    assert f"Incomplete sweep: {len(interrupted.jobs)} of 8 jobs" in report.stderr
    if sig != signal.SIGKILL:  # resuming is the same after either signal; shown once
        return
    complete_before = {
        p.parent.name: p.read_bytes() for p in folder.glob("*/meta.json")
    }  # jobs the rerun must not redo
    resumed = sweep(folder, *KILLED)
    assert resumed.returncode == 0, resumed.stderr
    for name, meta in complete_before.items():
        assert (folder / name / "meta.json").read_bytes() == meta, f"job {name} was redone"
    pd.testing.assert_frame_equal(_results(folder), uninterrupted)
    assert load_sweep(folder).complete


def test_a_glob_sweep_has_a_job_list_naming_every_config_of_the_group(tmp_path: Path) -> None:
    """The studies sweep ``scheme: glob(*)``: the job list expands it as Hydra's sweeper does, so
    the report can say "N of M jobs" for them too."""
    from fusion_arch.paths import CONFIG_MODULE

    folder = tmp_path / "sweep"
    result = sweep(folder, "scheme=glob(*)", "mc.runs=1", "hydra/launcher=basic")
    assert result.returncode == 0, result.stderr
    conf = Path(importlib.import_module(CONFIG_MODULE).__file__).parent
    schemes = sorted(p.stem for p in conf.glob("scheme/*.yaml"))
    manifest = json.loads((folder / "sweep.json").read_text())
    assert [j["overrides"][0] for j in manifest["jobs"]] == [f"scheme={s}" for s in schemes]
    report = load_sweep(folder)
    assert report.complete and report.coverage() == f"{len(schemes)} of {len(schemes)} jobs"
