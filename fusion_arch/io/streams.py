"""Turning recorded samples into :class:`~fusion_arch.log.Stream` objects (shared by the loaders).

A recorded stream is one run (K = 1), sorted by time, with exact repeats of a stamp dropped.
Its attrs are ``rate_hz`` = 1 / median sample interval, ``latency_s`` = 0 and ``averaging`` =
``"instant"``: a recorded message says nothing about the interval it averages over.
"""

from __future__ import annotations

import numpy as np

from fusion_arch.errors import LogError
from fusion_arch.log import Stream

__all__ = ["crop", "instant_stream", "median_rate_hz", "sorted_unique"]


def median_rate_hz(t: np.ndarray) -> float:
    """1 / median sample interval [Hz] of strictly increasing timestamps (N ≥ 2)."""
    if t.size < 2:
        raise LogError(f"a stream needs at least 2 samples to measure its rate, got {t.size}")
    return float(1.0 / np.median(np.diff(t)))


def sorted_unique(
    stamps_ns: np.ndarray, values: np.ndarray, t0_ns: int
) -> tuple[np.ndarray, np.ndarray, int]:
    """Relative times (N,) [s] from integer stamps [ns] and their values (N, d), sorted by stamp,
    exact stamp repeats dropped (the first kept); also the number dropped."""
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    order = np.argsort(stamps, kind="stable")
    stamps, values = stamps[order], np.asarray(values)[order]
    keep = np.ones(stamps.shape, dtype=bool)
    keep[1:] = np.diff(stamps) > 0
    t = (stamps[keep] - t0_ns).astype(np.float64) * 1e-9
    return t, values[keep], int(np.count_nonzero(~keep))


def crop(
    t: np.ndarray, values: np.ndarray, start_s: float | None, end_s: float | None
) -> tuple[np.ndarray, np.ndarray]:
    """The samples with start_s ≤ t ≤ end_s (a bound of None is open)."""
    keep = np.ones(t.shape, dtype=bool)
    if start_s is not None:
        keep &= t >= float(start_s)
    if end_s is not None:
        keep &= t <= float(end_s)
    return t[keep], values[keep]


def instant_stream(t: np.ndarray, values: np.ndarray) -> Stream:
    """A one-run stream of (N, d) values at times t (module doc for its attrs)."""
    attrs = {"rate_hz": median_rate_hz(t), "latency_s": 0.0, "averaging": "instant"}
    return Stream(t=t, values=np.asarray(values, dtype=np.float64)[np.newaxis], attrs=attrs)
