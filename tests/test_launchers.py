"""Every launcher runs the same jobs: equal results, a log per job folder, threads in meta.json;
the README's cluster examples compose (SLURM, Ray cluster) and run (Ray on one machine: the
``ray_local`` sweep below is the README's command, verbatim)."""

from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

SWEEP = ["scheme=dead_reckoning,indirect_feedback", "filter.rate_hz=5", "mc.runs=2"]
TIMING = ["cpu_s_per_sim_s", "batch_cpu_s_per_sim_s"]
LAUNCHERS = {
    "basic": ["hydra/launcher=basic"],
    "joblib": ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"],
    "submitit_local": ["hydra/launcher=submitit_local", "hydra.launcher.timeout_min=10"],
    # the README's Ray example, run verbatim (the same sweep, into multirun/ray_demo)
    "ray_local": None,
}


def _fusion_arch(args: list[str], cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "fusion_arch", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
        env={**os.environ, "CI": "1"},
    )


def _table(folder: Path) -> pd.DataFrame:
    tables = [pd.read_parquet(p) for p in sorted(folder.glob("*/results.parquet"))]
    assert len(tables) == 2
    frame = pd.concat(tables).drop(columns=TIMING)
    return frame.sort_values(["scheme", "run"]).reset_index(drop=True)


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory: pytest.TempPathFactory, repo_root: Path) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("launchers")
    folders = {}
    for name, launcher in LAUNCHERS.items():
        if launcher is None:
            (command,) = [c for c in _readme_commands(repo_root) if "hydra/launcher=ray_local" in c]
            args = _args(command)
            assert args[:4] == ["-m", *SWEEP], "the README's Ray example is this test's sweep"
            folder = root / "multirun" / "ray_demo"
        else:
            args = ["-m", *SWEEP, *launcher, f"hydra.sweep.dir={root / name}"]
            folder = root / name
        done = _fusion_arch(args, cwd=root)
        assert done.returncode == 0, f"{name}: {done.stderr[-3000:]}"
        folders[name] = folder
    return folders


@pytest.mark.slow
@pytest.mark.parametrize("launcher", [n for n in LAUNCHERS if n != "basic"])
def test_launcher_results_equal_the_basic_launchers(sweeps: dict[str, Path], launcher: str) -> None:
    # cpu time is measured: it differs between any two runs, launcher or not
    pd.testing.assert_frame_equal(_table(sweeps[launcher]), _table(sweeps["basic"]))


@pytest.mark.slow
@pytest.mark.parametrize("launcher", list(LAUNCHERS))
def test_every_job_folder_holds_its_own_log_and_thread_count(
    sweeps: dict[str, Path], launcher: str
) -> None:
    jobs = sorted(p for p in sweeps[launcher].iterdir() if p.is_dir() and p.name.isdigit())
    assert len(jobs) == 2
    for job in jobs:
        log = (job / "job.log").read_text()
        assert "Monte Carlo run(s)" in log and "mean final error" in log, f"{launcher}/{job.name}"
        threads = json.loads((job / "meta.json").read_text())["threads"]
        assert threads["threads"] >= 1 and threads["source"]
    if launcher == "ray_local":
        assert threads["source"] == "hydra.launcher.ray.remote.num_cpus" and threads["threads"] == 1
    if launcher == "joblib":
        assert threads["source"].endswith("/ 2 joblib jobs")


def _readme_commands(repo_root: Path) -> list[str]:
    text = (repo_root / "README.md").read_text(encoding="utf-8")
    section = text.split("## Running on a cluster", 1)[1].split("\n## ", 1)[0]
    return [
        line.strip()
        for block in re.findall(r"```bash\n(.*?)```", section, flags=re.DOTALL)
        for line in block.splitlines()
        if line.strip().startswith(".venv/bin/fusion-arch")
    ]


def _args(command: str) -> list[str]:
    return shlex.split(command)[1:]  # without ".venv/bin/fusion-arch"


def test_readme_names_a_slurm_and_two_ray_examples(repo_root: Path) -> None:
    commands = _readme_commands(repo_root)
    assert [c for c in commands if "slurm_study" in c] and len(
        [c for c in commands if "ray_" in c]
    ) == 2


@pytest.mark.parametrize("preset", ["slurm_study", "ray_cluster"])
def test_readme_cluster_examples_compose_verbatim(
    repo_root: Path, tmp_path: Path, preset: str
) -> None:
    (command,) = [c for c in _readme_commands(repo_root) if f"hydra/launcher={preset}" in c]
    done = _fusion_arch([*_args(command), "--cfg", "hydra"], cwd=tmp_path, timeout=120)
    assert done.returncode == 0, done.stderr
    shown = done.stdout
    if preset == "slurm_study":
        for expected in (
            "SlurmLauncher",
            "partition: cpu",
            "account: myproject",
            "qos: normal",
            "timeout_min: 240",
            "cpus_per_task: 2",
            "mem_gb: 8",
            "- module load python/3.11",
            "dir: /shared/fusion_arch/multirun/paper",
        ):
            assert expected in shown, expected
    else:
        for expected in ("RayLauncher", "address: auto", "num_cpus: 2"):
            assert expected in shown, expected


def test_slurm_and_ray_presets_compose_with_the_documented_overrides(tmp_path: Path) -> None:
    overrides = [
        ["hydra/launcher=submitit_slurm", "hydra.launcher.partition=cpu", "hydra.launcher.timeout_min=600"],
        ["hydra/launcher=ray", "+hydra.launcher.ray.init.num_cpus=2"],
        ["hydra/launcher=ray_local", "+hydra.launcher.ray.init.object_store_memory=100000000"],
    ]  # fmt: skip
    for extra in overrides:
        done = _fusion_arch(
            ["experiment=paper_reproduction", *extra, "--cfg", "hydra"], tmp_path, 120
        )
        assert done.returncode == 0, f"{extra}: {done.stderr}"
    missing_plus = _fusion_arch(
        ["experiment=paper_reproduction", "hydra/launcher=ray", "hydra.launcher.ray.init.num_cpus=2",
         "--cfg", "hydra"], tmp_path, 120,
    )  # fmt: skip
    assert missing_plus.returncode == 2
    assert missing_plus.stderr.count("\n") == 1 and "num_cpus" in missing_plus.stderr
