"""The project installs and tests itself: packaging, shipped data and configs, style.

The slow test builds the wheel, installs it in a fresh virtual environment and runs documented
commands from an empty folder, so a missing package-data entry or a path that only exists in a
checkout fails here and not on a user's machine.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
import venv
from pathlib import Path

import pandas as pd
import pytest
from hydra import compose, initialize_config_module

from fusion_arch.experiment import run
from fusion_arch.paths import CONFIG_MODULE, config_dir, data_root

REPO_ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())


def _source_packages() -> set[str]:
    """Every folder of fusion_arch/ that holds Python modules, as a dotted package name."""
    found = set()
    for module in (REPO_ROOT / "fusion_arch").rglob("*.py"):
        if "__pycache__" not in module.parts:
            found.add(".".join(module.parent.relative_to(REPO_ROOT).parts))
    return found


def test_pyproject_lists_every_package_of_the_source_tree() -> None:
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    assert _source_packages() <= listed
    assert {"fusion_arch.conf", "fusion_arch.datasets"} <= listed


def test_nothing_refers_to_the_developers_shared_folder() -> None:
    needle = "../" + "shared"  # split so this file does not match itself
    hits = subprocess.run(
        ["git", "grep", "-l", "-F", needle, "--", "."],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    if hits.returncode not in (0, 1):  # not a git checkout: search the files directly
        hits_list = [
            str(p)
            for p in REPO_ROOT.rglob("*")
            if p.is_file()
            and ".git" not in p.parts
            and ".venv" not in p.parts
            and needle in p.read_text(errors="ignore")
        ]
    else:
        hits_list = hits.stdout.split()
    assert hits_list == []


def test_real_logs_ship_with_their_licenses_and_provenance() -> None:
    real = data_root() / "real"
    readme = (data_root() / "README.md").read_text()
    for folder, files in {
        "jackal_test2": ["jackal_test2.bag", "LICENSE"],
        "librsf_indoor_uwb": ["Indoor_UWB_Input.txt", "Indoor_UWB_GT.txt", "LICENSE.txt"],
    }.items():
        for name in files:
            assert (real / folder / name).is_file(), f"{folder}/{name} missing"
        assert f"real/{folder}/" in readme, f"datasets/README.md has no provenance for {folder}"


def test_configuration_is_found_through_the_package() -> None:
    assert (config_dir() / "config.yaml").is_file()
    assert sorted(p.stem for p in (config_dir() / "dataset").glob("*.yaml")) == [
        "jackal_test2",
        "librsf_indoor_uwb",
        "rosbag",
        "sensorlog",
    ]


def test_dataset_job_runs_from_any_working_directory(tmp_path: Path, monkeypatch) -> None:
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        cfg = compose(
            "config",
            overrides=[
                "dataset=jackal_test2",
                "scheme=dead_reckoning",
                "filter.rate_hz=10",
                "output.dir=out",
            ],
        )
    run(cfg)
    table = pd.read_parquet(elsewhere / "out" / "results.parquet")
    assert table["scenario"].tolist() == ["jackal_test2"]


@pytest.mark.parametrize("command", [["check"], ["format", "--check"]])
def test_ruff_accepts_the_project(command: list[str]) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "ruff", *command, "."],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stdout + done.stderr


def _run(args: list[str], cwd: Path, timeout: float = 900) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    env["CI"] = "1"
    return subprocess.run(
        args, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env, check=False
    )


@pytest.mark.slow
def test_wheel_runs_documented_commands_from_an_empty_folder(tmp_path: Path) -> None:
    wheels = tmp_path / "wheels"
    built = _run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), "."],
        cwd=REPO_ROOT,
    )
    assert built.returncode == 0, built.stderr
    (wheel,) = wheels.glob("fusion_arch-*.whl")
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    bin_dir = env_dir / "bin"
    installed = _run([str(bin_dir / "python"), "-m", "pip", "install", "-q", str(wheel)], tmp_path)
    assert installed.returncode == 0, installed.stderr
    empty = tmp_path / "empty"
    empty.mkdir()
    for args, scenario in (
        (["scheme=indirect_feedback", "mc.runs=2"], "paper_corridor"),
        (["dataset=jackal_test2", "scheme=dead_reckoning", "filter.rate_hz=10"], "jackal_test2"),
    ):
        job = _run([str(bin_dir / "fusion-arch"), *args], cwd=empty)
        assert job.returncode == 0, f"fusion-arch {' '.join(args)}: {job.stderr}"
        tables = [pd.read_parquet(p) for p in empty.glob("outputs/*/*/results.parquet")]
        assert any(t["scenario"].iloc[0] == scenario for t in tables), job.stdout
    # the installed package, not the checkout, answered
    where = _run(
        [str(bin_dir / "python"), "-c", "import fusion_arch; print(fusion_arch.__file__)"], empty
    )
    assert str(env_dir) in where.stdout
