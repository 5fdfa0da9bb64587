"""Filter divergence: when a run's estimate stopped being a filter's estimate, with the reason.

``diverged`` means *filter* divergence, not a large error (Bar-Shalom, Li & Kirubarajan 2001
§5.4: a filter diverges when its errors leave the bounds its covariance states). A run is flagged
when any holds; the reasons are joined with "; ":

* "non-finite pose": the output pose holds NaN or infinity somewhere;
* the scheme's own flags (:attr:`~fusion_arch.estimate.Estimate.flags`): "covariance not
  finite" (a covariance with NaN, infinity or a negative variance after some update);
  a parameter estimate clipped onto its physical bound is counted (``parameter_bound_hits``),
  not flagged: the innovations tell whether the filter recovered;
* "NIS > 25 per dof over 10 s": the innovations' mean NIS per degree of freedom over some
  10 s window exceeds :data:`NIS_LIMIT` (a consistent filter averages 1) — needs no truth, so it
  also flags divergence on recorded logs;
* "NEES > 75 over 10 s" (simulation only): the mean pose NEES over some 10 s window exceeds
  :data:`NEES_LIMIT` (25 × the 3 degrees of freedom).

A large final error alone is not divergence (dead reckoning drifts without diverging); it has
its own column, ``final_err_exceeds_limit`` (final error > 10 % of the distance + 1 m).
"""

from __future__ import annotations

import numpy as np

from fusion_arch.estimate import Estimate

#: [s] length of the window the NIS and NEES tests average over
WINDOW_S = 10.0
#: mean NIS per degree of freedom over a window beyond which a run is diverged
NIS_LIMIT = 25.0
#: mean pose NEES (3 dof) over a window beyond which a run is diverged
NEES_LIMIT = 75.0
#: final error beyond this fraction of the distance travelled (plus the offset) exceeds the limit
EXCESS_DISTANCE_FRACTION = 0.10
#: [m] offset of that limit (short paths)
EXCESS_OFFSET_M = 1.0

__all__ = [
    "EXCESS_DISTANCE_FRACTION",
    "EXCESS_OFFSET_M",
    "NEES_LIMIT",
    "NIS_LIMIT",
    "WINDOW_S",
    "divergence",
    "final_error_exceeds_limit",
    "worst_window_mean",
]


def worst_window_mean(t: np.ndarray, values: np.ndarray, window_s: float = WINDOW_S) -> np.ndarray:
    """(K,) the largest mean of the finite values (K, U) over any window of ``window_s`` seconds
    of the update times ``t`` (U,) (NaN where a run has no finite value); a log shorter than the
    window is one window."""
    v = np.asarray(values, dtype=np.float64)
    k, u = v.shape
    if u == 0:
        return np.full(k, np.nan)
    ok = np.isfinite(v)
    total = np.concatenate([np.zeros((k, 1)), np.cumsum(np.where(ok, v, 0.0), axis=1)], axis=1)
    count = np.concatenate([np.zeros((k, 1)), np.cumsum(ok, axis=1)], axis=1)
    start = np.searchsorted(t, np.asarray(t) - window_s, side="right")
    start = np.minimum(start, np.arange(u))
    if t[-1] - t[0] < window_s:
        start[:] = 0
    sums = total[:, 1:] - total[:, start]
    counts = count[:, 1:] - count[:, start]
    with np.errstate(invalid="ignore", divide="ignore"):
        means = np.where(counts > 0, sums / counts, -np.inf)
    worst = np.max(means, axis=1)
    return np.where(np.isfinite(worst), worst, np.nan)


def divergence(estimate: Estimate, nees: np.ndarray | None = None) -> tuple[np.ndarray, list[str]]:
    """(diverged (K,), reasons) of an estimate; ``nees`` (K, U) the pose NEES per update when the
    truth is known (simulation)."""
    k = estimate.runs
    flags: list[tuple[str, np.ndarray]] = [
        ("non-finite pose", ~np.all(np.isfinite(estimate.pose), axis=(1, 2)))
    ]
    flags += [(reason, np.asarray(flag, dtype=bool)) for reason, flag in estimate.flags.items()]
    if estimate.update_t.size:
        with np.errstate(invalid="ignore", divide="ignore"):
            nis = np.where(estimate.nis_dof > 0, estimate.nis / estimate.nis_dof, np.nan)
        worst = worst_window_mean(estimate.update_t, nis)
        flags.append((f"NIS > {NIS_LIMIT:g} per dof over {WINDOW_S:g} s", worst > NIS_LIMIT))
        if nees is not None and np.size(nees):
            worst = worst_window_mean(estimate.update_t, nees)
            flags.append((f"NEES > {NEES_LIMIT:g} over {WINDOW_S:g} s", worst > NEES_LIMIT))
    matrix = np.stack([np.nan_to_num(f.astype(bool), nan=False) for _, f in flags], axis=1)
    reasons = ["; ".join(r for (r, _), on in zip(flags, row, strict=True) if on) for row in matrix]
    return matrix.any(axis=1) if k else np.zeros(0, dtype=bool), reasons


def final_error_exceeds_limit(final_error_m: np.ndarray, distance_m: float) -> np.ndarray:
    """(K,) final error > :data:`EXCESS_DISTANCE_FRACTION` · distance + :data:`EXCESS_OFFSET_M`."""
    limit = EXCESS_DISTANCE_FRACTION * distance_m + EXCESS_OFFSET_M
    return np.nan_to_num(np.asarray(final_error_m, dtype=np.float64), nan=-np.inf) > limit
