"""The sweeper plugin (hydra_plugins/fusion_arch_sweeper): Hydra's basic sweeper composing each
swept value once before launching instead of every job."""

from __future__ import annotations

import itertools
import subprocess
import sys
from pathlib import Path

from hydra_plugins.fusion_arch_sweeper import covering_jobs


def _sweep(folder: Path, schemes: str) -> subprocess.CompletedProcess[str]:
    """``fusion-arch -m`` over ``schemes`` × two rates, one run each, on the basic launcher."""
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "fusion_arch",
            "-m",
            schemes,
            "filter.rate_hz=1,2",
            "mc.runs=1",
            "hydra/launcher=basic",
            f"hydra.sweep.dir={folder}",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def test_covering_jobs_compose_every_override_once_in_batch_order() -> None:
    schemes = [f"scheme={s}" for s in "abcdefgh"]
    rates = [f"filter.rate_hz={r}" for r in (1, 2, 5, 10, 20, 50, 100)]
    batch = [[s, r, "mc.runs=2"] for s, r in itertools.product(schemes, rates)]
    chosen = covering_jobs(batch)
    assert len(chosen) == len(schemes) + len(rates) - 1  # 14 of the 56 jobs
    assert {o for job in chosen for o in job} == {o for job in batch for o in job}
    assert chosen == [job for job in batch if job in chosen]  # order kept
    assert covering_jobs([["a=1"], ["a=1"]]) == [["a=1"]]
    assert covering_jobs([]) == []


def test_a_bad_value_in_a_sweep_fails_before_any_job_starts(tmp_path: Path) -> None:
    """The bad value sits in the sweep's last job; the covering validation composes it before
    launching, so no job folder is made and the command says what is wrong in one line."""
    folder = tmp_path / "sweep"
    done = _sweep(folder, "scheme=dead_reckoning,kalman_magic")
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert lines == [
        "fusion-arch: error: scheme=kalman_magic is not an option of scheme; allowed: "
        + lines[0].split("allowed: ", 1)[1]
    ]
    assert "dead_reckoning" in lines[0]
    assert not [p for p in folder.glob("*") if p.is_dir()]  # no job started


def test_the_study_runs_with_the_plugin_sweeper(tmp_path: Path) -> None:
    """A real sweep goes through FusionArchSweeper (the default of conf/config.yaml) and runs
    every job of the grid."""
    folder = tmp_path / "grid"
    done = _sweep(folder, "scheme=dead_reckoning,gyrodometry")
    assert done.returncode == 0, done.stderr
    assert len(list(folder.glob("*/results.parquet"))) == 4
    multirun = (folder / "multirun.yaml").read_text()
    assert "hydra_plugins.fusion_arch_sweeper.FusionArchSweeper" in multirun
