"""χ² consistency statistics of a Kalman filter (Bar-Shalom, Li & Kirubarajan 2001, §5.4).

For a consistent filter the normalised estimation error squared ``NEES = eᵀ P⁻¹ e`` (e = x̂ − x,
dimension n) is χ²(n) distributed, and so is the normalised innovation squared ``NIS = yᵀ S⁻¹ y``
(dimension m). Averaged over N independent Monte Carlo runs, N·ε̄ ~ χ²(N·n) (§5.4.2), so the
two-sided acceptance region of the *average* at confidence c is::

    [chi2.ppf((1 − c)/2, N n) / N,  chi2.ppf((1 + c)/2, N n) / N]

The same holds for a time average of NIS over T steps of one run (innovations are white), with
N = T, or over runs and steps together (N = K·T).
"""

from __future__ import annotations

import functools

import numpy as np

__all__ = ["chi2_band", "chi2_gate_threshold", "normalized_estimation_error_squared"]


def chi2_band(dof: int, runs: int, confidence: float = 0.95) -> tuple[float, float]:
    """Two-sided ``confidence`` band (low, high) of the average of ``runs`` χ²(``dof``) values."""
    if int(dof) != dof or dof < 1:
        raise ValueError(f"dof must be a positive integer, got {dof}")
    if int(runs) != runs or runs < 1:
        raise ValueError(f"runs must be a positive integer, got {runs}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    from scipy.stats import chi2  # here: scipy.stats costs ≈ 0.8 s to import, every process

    total = int(dof) * int(runs)
    tail = 0.5 * (1.0 - confidence)
    low, high = chi2.ppf([tail, 1.0 - tail], total)
    return float(low) / int(runs), float(high) / int(runs)


@functools.cache
def chi2_gate_threshold(gate_probability: float, dof: int) -> float:
    """NIS gate ``chi2.ppf(gate_probability, dof)``: a consistent filter passes with that chance.
    Cached: the compass gate asks for the same threshold at every update (one ``chi2.ppf`` call
    costs tens of µs)."""
    from scipy.stats import chi2

    if not 0.0 < gate_probability < 1.0:
        raise ValueError(f"gate_probability must be in (0, 1), got {gate_probability}")
    if int(dof) != dof or dof < 1:
        raise ValueError(f"dof must be a positive integer, got {dof}")
    return float(chi2.ppf(gate_probability, int(dof)))


def normalized_estimation_error_squared(error: np.ndarray, covariance: np.ndarray) -> np.ndarray:
    """NEES eᵀ P⁻¹ e per run for errors (K, n) and covariances (K, n, n), via a Cholesky solve."""
    e = np.asarray(error, dtype=np.float64)
    P = np.asarray(covariance, dtype=np.float64)
    if e.ndim != 2 or P.shape != (*e.shape, e.shape[1]):
        raise ValueError(
            f"error must be (K, n) and covariance (K, n, n), got {e.shape} and {P.shape}"
        )
    L = np.linalg.cholesky(P)
    whitened = np.linalg.solve(L, e[:, :, None])[:, :, 0]
    return np.einsum("ki,ki->k", whitened, whitened)
