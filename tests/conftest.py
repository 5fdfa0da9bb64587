"""Shared fixtures. The real logs ship with the project under datasets/real (see datasets/README.md)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from fusion_arch.paths import data_root

REPO_ROOT = Path(__file__).resolve().parents[1]
# Support modules shared by the test folders: tests/schemes/scheme_support.py (configured schemes,
# cached logs), tests/nav/nav_test_support.py (analytic motions, finite differences) and
# tests/io/bag_support.py (synthetic ROS bags).
for _support in ("schemes", "nav", "io"):
    sys.path.insert(0, str(Path(__file__).resolve().parent / _support))


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO_ROOT


@pytest.fixture(scope="session")
def real_datasets() -> Path:
    """The folder of the shipped real logs (one sub-folder per log, each with its license)."""
    return data_root() / "real"


@pytest.fixture(autouse=True)
def _no_kept_simulation():
    """Every test starts and ends without a kept simulation (fusion_arch.pipeline), so that no
    test reuses another's log."""
    from fusion_arch.pipeline import clear_simulation_cache

    clear_simulation_cache()
    yield
    clear_simulation_cache()
