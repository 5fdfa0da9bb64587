"""Filter consistency: pose NEES against truth and NIS per degree of freedom.

NEES (Bar-Shalom, Li & Kirubarajan 2001, §5.4.2): at each filter update u of run k,
ε_ku = e_kuᵀ P_ku⁻¹ e_ku with e = estimated − true pose (x, y, θ; heading difference wrapped) and
P the 3×3 pose covariance the scheme reports just after the update. For a consistent filter
ε ~ χ²(3); the mean over K runs lies in :func:`nees_band` with the stated confidence. An update
whose covariance is not finite or is numerically singular (condition number above
:data:`SINGULAR_CONDITION`, or a non-positive eigenvalue) gets NaN and is skipped by the means.

NIS: schemes report NIS and its degrees of freedom (the number of scalar measurements used) per
update; the per-run summary is the mean of NIS/dof over the updates with dof > 0 (≈ 1 when the
innovations are consistent).
"""

from __future__ import annotations

import numpy as np

from fusion_arch.estimate import Estimate
from fusion_arch.filters.consistency import chi2_band, normalized_estimation_error_squared
from fusion_arch.log import SensorLog
from fusion_arch.metrics.trajectory import pose_errors
from fusion_arch.truth_sampling import pose_at

#: Covariances with λ_max / λ_min above this are treated as singular (their NEES is NaN).
SINGULAR_CONDITION = 1e12
#: Tolerance [s] when locating the update times on the estimate's time grid.
TIME_MATCH_TOLERANCE_S = 1e-9

__all__ = [
    "SINGULAR_CONDITION",
    "finite_mean",
    "nees_band",
    "nis_per_dof_mean",
    "pose_nees",
    "update_indices",
]


def _require_truth(log: SensorLog, what: str):
    if log.truth is None:
        raise ValueError(f"{what} needs a log with truth (simulated); this log has none")
    return log.truth


def update_indices(estimate: Estimate) -> np.ndarray:
    """(U,) index into ``estimate.t`` of every update time (the output pose after the update)."""
    t, u = np.asarray(estimate.t), np.asarray(estimate.update_t)
    if u.size == 0:
        return np.zeros(0, dtype=np.intp)
    idx = np.clip(np.searchsorted(t, u), 0, t.size - 1)
    left = np.clip(idx - 1, 0, t.size - 1)
    idx = np.where(np.abs(t[left] - u) < np.abs(t[idx] - u), left, idx)
    if np.any(np.abs(t[idx] - u) > TIME_MATCH_TOLERANCE_S):
        worst = float(np.max(np.abs(t[idx] - u)))
        raise ValueError(
            f"estimate.update_t must be times of estimate.t (the pose after each update);"
            f" the worst update time is {worst:.3g} s from the grid"
        )
    return idx


def _regular(covariance: np.ndarray) -> np.ndarray:
    """(...) bool: finite, symmetric-positive-definite and not numerically singular.

    Decided by the eigenvalues of the symmetric part, λ_min > 0 and λ_max ≤
    :data:`SINGULAR_CONDITION` λ_min. A 3×3 covariance that is certainly regular skips them:
    Sylvester's leading minors a₁₁, m₂, det positive (Horn & Johnson 2013, Thm 7.2.5) and
    λ_max/λ_min ≤ tr³/(4 det) (λ_max ≤ tr and λ₂λ₃ ≤ (tr/2)²) at most 1 % of the limit. The margins
    (det ≥ 2.5e-11 tr³, m₂ ≥ 1e-10 tr²) are four orders or more above the rounding of the minors
    (≈ 1e-15 tr³ and tr²), so the computed test implies the exact one: the same answer as
    the eigenvalues, which the doubtful rest still goes through."""
    finite = np.all(np.isfinite(covariance), axis=(-2, -1))
    safe = np.where(finite[..., None, None], covariance, np.eye(covariance.shape[-1]))
    symmetric = 0.5 * (safe + np.swapaxes(safe, -1, -2))
    regular = np.zeros(finite.shape, dtype=bool)
    if symmetric.shape[-1] == 3:
        regular = finite & _certainly_regular_3x3(symmetric)
    doubtful = finite & ~regular
    if doubtful.any():
        eig = np.linalg.eigvalsh(symmetric[doubtful])
        regular[doubtful] = (eig[:, 0] > 0) & (eig[:, -1] <= SINGULAR_CONDITION * eig[:, 0])
    return regular


def _certainly_regular_3x3(s: np.ndarray) -> np.ndarray:
    """(...) bool: symmetric 3×3 ``s`` is positive definite with λ_max/λ_min ≤ 1e-2 ·
    :data:`SINGULAR_CONDITION`, by its leading minors and trace (``_regular``)."""
    a, b, c = s[..., 0, 0], s[..., 1, 1], s[..., 2, 2]
    d, e, f = s[..., 0, 1], s[..., 0, 2], s[..., 1, 2]
    minor = a * b - d * d
    det = a * (b * c - f * f) - d * (d * c - f * e) + e * (d * f - b * e)
    trace = a + b + c
    with np.errstate(over="ignore", invalid="ignore"):
        return (
            (a > 0)
            & (minor > 1e-10 * trace**2)
            & (4.0 * 1e-2 * SINGULAR_CONDITION * det >= trace**3)
        )


def pose_nees(log: SensorLog, estimate: Estimate) -> tuple[np.ndarray, np.ndarray]:
    """Update times (U,) and the pose NEES (K, U) of every run; NaN where the covariance is singular."""
    truth = _require_truth(log, "pose_nees")
    idx = update_indices(estimate)
    k, u = estimate.runs, idx.size
    nees = np.full((k, u), np.nan)
    if u == 0:
        return np.asarray(estimate.update_t, dtype=np.float64).copy(), nees
    truth_pose = pose_at(truth, estimate.update_t)
    error = pose_errors(estimate.pose[:, idx], truth_pose[None])  # (K, U, 3)
    covariance = np.asarray(estimate.pose_covariance, dtype=np.float64)
    ok = _regular(covariance) & np.all(np.isfinite(error), axis=-1)
    if ok.any():
        nees[ok] = normalized_estimation_error_squared(error[ok], covariance[ok])
    return np.asarray(estimate.update_t, dtype=np.float64).copy(), nees


def nees_band(runs: int, dof: int = 3, confidence: float = 0.95) -> tuple[float, float]:
    """Two-sided ``confidence`` band of the mean NEES over ``runs`` runs (χ²(runs·dof)/runs)."""
    return chi2_band(dof, runs, confidence)


def finite_mean(values: np.ndarray, axis: int = -1) -> np.ndarray:
    """Mean over ``axis`` of the finite entries; NaN where there is none (no warning)."""
    v = np.asarray(values, dtype=np.float64)
    finite = np.isfinite(v)
    count = finite.sum(axis=axis)
    total = np.where(finite, v, 0.0).sum(axis=axis)
    return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def nis_per_dof_mean(estimate: Estimate) -> np.ndarray:
    """(K,) mean of NIS / dof over the updates with dof > 0 and a finite NIS; NaN if none."""
    nis = np.asarray(estimate.nis, dtype=np.float64)
    dof = np.asarray(estimate.nis_dof, dtype=np.float64)
    used = (dof > 0) & np.isfinite(nis)
    ratio = np.where(used, nis / np.where(used, dof, 1.0), np.nan)
    return finite_mean(ratio, axis=-1) if ratio.size else np.full(estimate.runs, np.nan)
