"""The one way this project compiles a numba kernel (:mod:`fusion_arch.filters.compiled`,
:mod:`fusion_arch.nav.compiled`).

:func:`compiled` is ``numba.njit(cache=True)``: the machine code is cached on disk next to the
module, else in numba's user-wide cache (``NUMBA_CACHE_DIR`` to choose); where no cache location
is writable the kernel is compiled in every process instead of failing at import. numba is
imported by :func:`compiled` itself, which only the compiled-kernel modules call, and those are
imported lazily by their callers (a scheme's navigation, a filter backend), so a process that
runs no scheme (a report, a config check) does not pay numba's import. :func:`contiguous` is the
one conversion of the callers' arrays into the layout the kernels take.

Numba's disk cache is keyed on the kernel module's own source: module-level constants a kernel
reads from *other* modules (the parameter indices of :mod:`fusion_arch.nav.parameters`, the
source codes of :mod:`fusion_arch.nav.navigation`, ``nav.arc.SERIES_LIMIT``) are frozen into the
cached machine code, and so are the kernels a kernel calls from another module (the compiled
loops of :mod:`fusion_arch.schemes.compiled`). After editing one of those, delete the
``__pycache__/*.nbi``/``*.nbc`` files
(or point ``NUMBA_CACHE_DIR`` at a fresh folder); a fresh clone has no cache.
"""

from __future__ import annotations

import gc
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["compiled", "contiguous", "settle_heap"]


def compiled(function: Callable[..., Any]) -> Callable[..., Any]:
    """``function`` compiled in nopython mode, cached on disk where a cache is writable."""
    from numba import njit  # here: importing this module for :func:`contiguous` costs nothing

    try:
        return njit(cache=True)(function)
    except RuntimeError:  # no writable cache location: compile in every process instead
        return njit(function)


def contiguous(array: Any, dtype: Any = np.float64) -> np.ndarray:
    """``array`` as a writable C-contiguous array of ``dtype`` (float64 by default; a copy only
    where needed): the layout the compiled kernels are called with, so one compiled version
    serves every call. Writable too, because numba types a read-only array apart: the log a
    worker reuses from the previous job (``fusion_arch.pipeline``) holds read-only arrays, and
    its compass headings made every compiled loop compile (or load) a second version inside the
    first timed run of each worker (12–23 s of a job's ``scheme_cpu_s`` after a cache reset)."""
    out = np.ascontiguousarray(array, dtype=dtype)
    return out if out.flags.writeable else out.copy()


def settle_heap() -> None:
    """Collect the garbage, then freeze what is alive (``gc.freeze``): the objects loaded so far
    — numba and the kernels it loaded, ≈ 200,000 — leave the collector's generations, so a full
    collection falling inside a timed run scans only what the run itself allocated.

    Measured (``Scheme.run`` of ``direct_filter`` and ``indirect_feedback`` on
    ``waypoint_tour``, K = 1, 10 Hz, four runs after ``prepare``, ``gc.callbacks``): unfrozen, one
    run in four held a full collection of 100–140 ms, against a run of 0.15–0.3 s; frozen, no
    collection above 1 ms. The first call scans the whole heap once (≈ 0.1 s); later calls only
    what was allocated since. Frozen objects are still freed when their reference count drops
    to zero; only reference cycles among them are no longer collected."""
    gc.collect()
    gc.freeze()
