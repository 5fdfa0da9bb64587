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
loops of :mod:`fusion_arch.schemes.compiled`). So a cache can outlive the code it was compiled
from: after the compass gate of :mod:`fusion_arch.filters.compiled` changed, the cached loops of
:mod:`fusion_arch.schemes.compiled` went on running the old gate (held-out-like direct filter,
run 0: 3.78 m where the new code gives 1.58 m) until the cache files were deleted. Therefore
:func:`compiled` first checks, once per process, a digest of every source file of the package
against the one the in-package cache was compiled from (:func:`refresh_cache`, a stamp file in
``fusion_arch/__pycache__``), and deletes the package's ``__pycache__/*.nbi``/``*.nbc`` files when
they differ — after a ``git pull``, an edit or an upgrade in place. A cache elsewhere
(``NUMBA_CACHE_DIR``, numba's user-wide cache for a read-only install) is not checked: point
``NUMBA_CACHE_DIR`` at a fresh folder after changing the code there.
"""

from __future__ import annotations

import functools
import gc
import hashlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["compiled", "contiguous", "refresh_cache", "settle_heap", "sources_digest"]

#: the package whose sources the cached machine code depends on
PACKAGE_ROOT = Path(__file__).resolve().parent
#: in ``PACKAGE_ROOT/__pycache__``: the digest of the sources the cache was compiled from
CACHE_STAMP = "numba_sources.sha256"


def sources_digest(root: Path = PACKAGE_ROOT) -> str:
    """SHA-256 over every ``*.py`` file under ``root`` (relative path and content, sorted)."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
    return digest.hexdigest()


def refresh_cache(root: Path = PACKAGE_ROOT) -> int:
    """Delete numba's cache files (``__pycache__/*.nbi``, ``*.nbc``) under ``root`` unless the
    stamp says they were compiled from the sources there now, then write the stamp; returns
    the number of files deleted. Unwritable folders are left as they are (module doc)."""
    stamp = root / "__pycache__" / CACHE_STAMP
    digest = sources_digest(root)
    try:
        if stamp.read_text() == digest:
            return 0
    except OSError:
        pass
    removed = 0
    for suffix in ("*.nbi", "*.nbc"):
        for path in root.rglob(suffix):
            if path.parent.name != "__pycache__":
                continue
            try:
                path.unlink()
                removed += 1
            except OSError:
                pass
    try:
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:
        pass
    return removed


@functools.cache
def _checked_cache() -> int:
    return refresh_cache()


def compiled(function: Callable[..., Any]) -> Callable[..., Any]:
    """``function`` compiled in nopython mode, cached on disk where a cache is writable (the
    package's cache checked against its sources first, :func:`refresh_cache`)."""
    from numba import njit  # here: importing this module for :func:`contiguous` costs nothing

    _checked_cache()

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
