"""The orphan guard: a sweep worker whose sweep process is gone does not run a job."""

from __future__ import annotations

import os
import socket
import subprocess
import sys

import pytest

from fusion_arch.job_resources import MAIN_HOST_VARIABLE, MAIN_PID_VARIABLE

PROBE = "from fusion_arch.job_resources import watch_parent; print(watch_parent())"


def _dead_pid() -> int:
    probe = subprocess.Popen([sys.executable, "-c", "pass"])
    probe.wait()
    return probe.pid


def _probe(pid: int, host: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, MAIN_PID_VARIABLE: str(pid), MAIN_HOST_VARIABLE: host}
    return subprocess.run(
        [sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=60
    )


def test_a_worker_whose_sweep_died_exits_before_its_job() -> None:
    """A loky worker can take a queued job after the sweep's process was killed; it must not
    start it (exit status 75, EX_TEMPFAIL; the job folder stays incomplete for the rerun)."""
    result = _probe(_dead_pid(), socket.gethostname())
    assert result.returncode == 75 and result.stdout == "", result


@pytest.mark.parametrize("case", ["other host", "alive, not the parent"])
def test_another_process_tree_is_left_alone(case: str) -> None:
    """A SLURM job inherits the submitting host's PID, which means nothing on its node; a
    process of another tree whose sweep process lives is not ours to watch."""
    if case == "other host":
        result = _probe(_dead_pid(), "some-other-node")
    else:
        result = _probe(1, socket.gethostname())  # init: alive, not the probe's parent
    assert result.returncode == 0 and result.stdout.strip() == "False", result
