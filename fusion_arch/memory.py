"""Large K in bounded memory: the Monte Carlo runs of a job processed in chunks.

Run r of a K-run simulation equals a single-run simulation of run r bit for bit
(:func:`fusion_arch.simulation.simulate`), and every scheme and metric treats runs independently,
so a job may simulate, estimate and score its runs in consecutive chunks and concatenate the rows:
the results table equals the one-batch table exactly.

**Budget** (``job.memory_budget_gb``): the peak resident memory the job may use, the process's
baseline (interpreter, libraries, the shared truth) included. Default:
:data:`DEFAULT_BUDGET_FRACTION` of the machine's memory (the cgroup limit if there is one, else
the physical memory) divided by the jobs the launcher runs at once on one machine.

**Chunk size.** The first chunk comes from a model of the memory one run needs,
:func:`estimated_bytes_per_run` — bytes per navigation step, per filter update and per sensor
value, from measurements of this project's schemes (indirect_feedback on waypoint_tour at 100 Hz:
21–27 MB per run measured, 30 MB modelled; paper_corridor at 10 Hz: 0.6 MB measured, 1.2 MB
modelled). After every chunk the job's measured peak RSS (Linux ``VmHWM``, reset before each
chunk) replaces the model: the next chunk is sized from the measured bytes per run of the
previous chunk times :data:`MEASURED_SAFETY`, so a wrong model costs one chunk, not the machine.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

__all__ = [
    "DEFAULT_BUDGET_FRACTION",
    "ChunkPlanner",
    "current_rss_bytes",
    "default_budget_bytes",
    "estimated_bytes_per_run",
    "machine_memory_bytes",
    "peak_rss_bytes",
    "reset_peak_rss",
]

#: Share of the machine's memory the jobs running at once may use together.
DEFAULT_BUDGET_FRACTION = 0.5
#: Memory model (bytes per run): per navigation (sensor-rate) step, per filter update and per
#: sensor value of the log, rounded up from measurements of the six schemes.
BYTES_PER_NAV_STEP = 200
BYTES_PER_UPDATE = 500
BYTES_PER_SENSOR_VALUE = 32
#: Safety factor on the measured bytes per run of earlier chunks.
MEASURED_SAFETY = 1.15
#: Headroom kept below the budget for what a chunk allocates besides its runs.
HEADROOM = 0.8
GIB = 1024**3


def _meminfo(key: str) -> int | None:
    try:
        text = Path("/proc/meminfo").read_text()
    except OSError:
        return None
    found = re.search(rf"^{key}:\s+(\d+) kB", text, flags=re.MULTILINE)
    return int(found.group(1)) * 1024 if found else None


def _cgroup_limit() -> int | None:
    for path in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            text = Path(path).read_text().strip()
        except OSError:
            continue
        if text.isdigit() and int(text) < 1 << 60:
            return int(text)
    return None


def machine_memory_bytes() -> int:
    """The memory this process may use at most: the cgroup limit, else the physical memory."""
    total = _meminfo("MemTotal")
    if total is None:
        try:
            total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
        except (ValueError, OSError, AttributeError):
            total = 4 * GIB
    limit = _cgroup_limit()
    return min(total, limit) if limit else total


def default_budget_bytes(parallel_jobs: int = 1) -> int:
    """:data:`DEFAULT_BUDGET_FRACTION` of the machine's memory shared by ``parallel_jobs``."""
    return int(DEFAULT_BUDGET_FRACTION * machine_memory_bytes() / max(1, int(parallel_jobs)))


def _status_kib(key: str) -> int | None:
    try:
        text = Path("/proc/self/status").read_text()
    except OSError:
        return None
    found = re.search(rf"^{key}:\s+(\d+) kB", text, flags=re.MULTILINE)
    return int(found.group(1)) * 1024 if found else None


def current_rss_bytes() -> int | None:
    """Resident memory of this process now (None where /proc is not available)."""
    return _status_kib("VmRSS")


def peak_rss_bytes() -> int | None:
    """Peak resident memory since the start or the last :func:`reset_peak_rss`."""
    peak = _status_kib("VmHWM")
    if peak is not None:
        return peak
    try:
        import resource

        return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024
    except (ImportError, OSError):
        return None


def reset_peak_rss() -> bool:
    """Reset the peak to the current RSS (Linux ≥ 4.0); False where that is not possible."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:
        return False
    return True


def estimated_bytes_per_run(nav_steps: int, updates: int, sensor_values: int) -> int:
    """Modelled peak bytes one run of a chunk needs (module doc)."""
    return int(
        BYTES_PER_NAV_STEP * nav_steps
        + BYTES_PER_UPDATE * updates
        + BYTES_PER_SENSOR_VALUE * sensor_values
    )


@dataclass
class ChunkPlanner:
    """Consecutive run chunks of a job that fit ``budget_bytes`` (module doc)."""

    runs: list[int]
    budget_bytes: int
    modelled_bytes_per_run: int
    baseline_bytes: int
    measured_bytes_per_run: float = 0.0
    #: the most runs a chunk may hold whatever the memory allows (None: no limit)
    max_runs_per_chunk: int | None = None
    chunk_sizes: list[int] = field(default_factory=list)
    peaks: list[int] = field(default_factory=list)

    @property
    def available_bytes(self) -> float:
        return HEADROOM * self.budget_bytes - self.baseline_bytes

    def runs_per_chunk(self) -> int:
        """How many runs the next chunk may hold (at least 1)."""
        if self.measured_bytes_per_run > 0:
            per_run = MEASURED_SAFETY * self.measured_bytes_per_run
        else:
            per_run = float(self.modelled_bytes_per_run)
        per_run = max(per_run, 1.0)
        fits = max(1, math.floor(self.available_bytes / per_run))
        return fits if self.max_runs_per_chunk is None else min(fits, self.max_runs_per_chunk)

    def fits_in_one_chunk(self) -> bool:
        return self.runs_per_chunk() >= len(self.runs)

    def observe(self, chunk_runs: int, peak_bytes: int | None) -> None:
        """Record a chunk's measured peak RSS and update the measured bytes per run."""
        self.chunk_sizes.append(chunk_runs)
        if peak_bytes is None:
            return
        self.peaks.append(peak_bytes)
        self.measured_bytes_per_run = max(0.0, peak_bytes - self.baseline_bytes) / max(
            1, chunk_runs
        )

    def chunks(self) -> Iterator[list[int]]:
        """Yield the run indices of each chunk; call :meth:`observe` after processing each."""
        start = 0
        while start < len(self.runs):
            size = self.runs_per_chunk()
            yield self.runs[start : start + size]
            start += size
