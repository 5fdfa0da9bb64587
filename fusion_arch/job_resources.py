"""What one job may use of its machine: BLAS threads, memory share, and its parent's lifetime.

**Threads.** numpy's BLAS would start one thread per core in every job, so several jobs on one
node oversubscribe it. A job sets its BLAS thread count (threadpoolctl) from, in this order:
``job.threads``; ``SLURM_CPUS_PER_TASK``; the launcher's CPUs per job
(``hydra.launcher.cpus_per_task`` for submitit, ``hydra.launcher.ray.remote.num_cpus`` for Ray,
the cores divided by ``hydra.launcher.n_jobs`` for joblib); else every core it may run on (the
basic launcher runs one job at a time). The choice and its source go into ``meta.json``.

**Parallel jobs** (for the default memory budget, :mod:`fusion_arch.memory`): joblib's
``n_jobs`` (−1: every core), the cores over Ray's CPUs per job, else 1 (one job per process and
allocation). A launcher that states each job's memory (submitit's ``mem_gb``) sets the budget.

**Orphans.** A job running in a worker process of the sweep's own process (joblib's workers)
watches its parent; if the parent dies (SIGKILL), the job ends at once instead of running on
unsupervised. Its folder is left incomplete, and the resumed sweep redoes it.
"""

from __future__ import annotations

import os
import socket
import threading
import time
from dataclasses import dataclass
from typing import Any

from omegaconf import DictConfig, OmegaConf

__all__ = [
    "MAIN_HOST_VARIABLE",
    "MAIN_PID_VARIABLE",
    "ThreadChoice",
    "apply_threads",
    "choose_threads",
    "launcher_memory_bytes",
    "parallel_jobs",
    "watch_parent",
]

#: Environment variable holding the PID of the process that started the sweep …
MAIN_PID_VARIABLE = "FUSION_ARCH_MAIN_PID"
#: … and the host it runs on (a PID means nothing on another node, e.g. a SLURM job's).
MAIN_HOST_VARIABLE = "FUSION_ARCH_MAIN_HOST"
WATCH_INTERVAL_S = 0.2
_watching: set[int] = set()


def available_cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _launcher(hydra_cfg: DictConfig | None) -> tuple[str, Any]:
    if hydra_cfg is None:
        return "", None
    launcher = OmegaConf.select(hydra_cfg, "launcher", default=None)
    target = str(OmegaConf.select(hydra_cfg, "launcher._target_", default="") or "")
    return target, launcher


def parallel_jobs(hydra_cfg: DictConfig | None) -> int:
    """How many jobs of this sweep run at once on one machine (see the module doc)."""
    target, launcher = _launcher(hydra_cfg)
    if launcher is None:
        return 1
    if "joblib" in target.lower():
        n_jobs = OmegaConf.select(launcher, "n_jobs", default=-1)
        try:
            n = int(n_jobs)
        except (TypeError, ValueError):
            return 1
        return available_cores() if n < 0 else max(1, n)
    if "ray" in target.lower():
        per_job = OmegaConf.select(launcher, "ray.remote.num_cpus", default=None)
        if isinstance(per_job, int | float) and not isinstance(per_job, bool) and per_job >= 1:
            return max(1, available_cores() // int(per_job))
    return 1


def launcher_memory_bytes(hydra_cfg: DictConfig | None) -> int | None:
    """The memory the launcher gives each job (submitit's ``mem_gb``), or None."""
    _, launcher = _launcher(hydra_cfg)
    mem_gb = OmegaConf.select(launcher, "mem_gb", default=None) if launcher is not None else None
    if isinstance(mem_gb, int | float) and not isinstance(mem_gb, bool) and mem_gb > 0:
        return int(float(mem_gb) * 1024**3)
    return None


@dataclass(frozen=True)
class ThreadChoice:
    threads: int
    source: str


def choose_threads(job_threads: Any, hydra_cfg: DictConfig | None) -> ThreadChoice:
    """The BLAS thread count of this job and where it came from (module doc)."""
    if job_threads is not None:
        return ThreadChoice(int(job_threads), "job.threads")
    slurm = os.environ.get("SLURM_CPUS_PER_TASK", "")
    if slurm.isdigit() and int(slurm) > 0:
        return ThreadChoice(int(slurm), "SLURM_CPUS_PER_TASK")
    target, launcher = _launcher(hydra_cfg)
    if launcher is not None:
        for key, source in (
            ("cpus_per_task", "hydra.launcher.cpus_per_task"),
            ("ray.remote.num_cpus", "hydra.launcher.ray.remote.num_cpus"),
        ):
            value = OmegaConf.select(launcher, key, default=None)
            if isinstance(value, int | float) and not isinstance(value, bool) and value >= 1:
                return ThreadChoice(int(value), source)
        if "joblib" in target.lower():
            jobs = parallel_jobs(hydra_cfg)
            return ThreadChoice(
                max(1, available_cores() // jobs), f"{available_cores()} cores / {jobs} joblib jobs"
            )
    return ThreadChoice(available_cores(), "every core of the process")


def apply_threads(threads: int) -> dict[str, Any]:
    """Limit the BLAS (and OpenMP) thread pools of this process; return what was set."""
    from threadpoolctl import threadpool_info, threadpool_limits

    threadpool_limits(limits=int(threads))
    pools = [
        {k: p.get(k) for k in ("user_api", "internal_api", "num_threads")}
        for p in threadpool_info()
    ]
    return {"threads": int(threads), "pools": pools}


def _alive(pid: int) -> bool:
    """The process ``pid`` exists (signal 0 probes without sending anything)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def watch_parent() -> bool:
    """In a worker of the sweep's process, end this process when that parent dies.

    Returns True if a watchdog was started (this process is a child of the sweep's process).
    """
    main = os.environ.get(MAIN_PID_VARIABLE, "")
    if not main.isdigit() or int(main) == os.getpid():
        return False
    parent = int(main)
    if os.getppid() != parent:
        same_host = os.environ.get(MAIN_HOST_VARIABLE) == socket.gethostname()
        if same_host and not _alive(parent):  # a worker took this job after the sweep died
            os._exit(75)
        return False  # another process tree (a launcher's own worker): not ours to watch
    if parent in _watching:  # a reused worker: one watchdog is enough
        return True
    _watching.add(parent)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(WATCH_INTERVAL_S)
        os._exit(75)  # EX_TEMPFAIL: the parent is gone; the job folder stays incomplete

    threading.Thread(target=watch, name="fusion-arch-parent-watch", daemon=True).start()
    return True
