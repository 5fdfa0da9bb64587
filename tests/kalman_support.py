"""The numpy backend's former batched joint update (matmul / einsum over the K runs, the gain
from an explicit inverse of S), kept as the second route the compiled loop
(:func:`fusion_arch.filters.compiled.joint_update`) is tested equal to and timed against."""

from __future__ import annotations

import numpy as np


def batched_joint_update(
    x: np.ndarray,
    P: np.ndarray,
    y: np.ndarray,
    H: np.ndarray,
    R: np.ndarray,
    consider: tuple[int, ...] = (),
    threshold: float | None = None,
) -> tuple[np.ndarray, ...]:
    """(x, P, S, NIS, accepted) of every run: Kᵀ = S⁻¹ H P, A = P − K (H P),
    P ← sym(A − (A Hᵀ) Kᵀ + K R Kᵀ); consider states' gain rows zero; a run whose NIS is not
    ≤ ``threshold`` keeps its prior."""
    HP = H @ P
    S = HP @ np.swapaxes(H, -1, -2) + R
    solution = np.linalg.inv(S) @ np.concatenate([HP, y[:, :, None]], axis=2)
    n = x.shape[1]
    gain_transposed = solution[:, :, :n].copy()
    nis = np.einsum("km,km->k", y, solution[:, :, n])
    gain_transposed[:, :, list(consider)] = 0.0
    gain = np.swapaxes(gain_transposed, -1, -2)
    x_post = x + np.einsum("knm,km->kn", gain, y)
    A = P - gain @ HP
    P_post = A - (A @ np.swapaxes(H, -1, -2)) @ gain_transposed + gain @ R @ gain_transposed
    P_post = 0.5 * (P_post + np.swapaxes(P_post, -1, -2))
    accepted = np.ones(len(x), dtype=bool) if threshold is None else nis <= threshold
    x_post = np.where(accepted[:, None], x_post, x)
    P_post = np.where(accepted[:, None, None], P_post, P)
    return x_post, P_post, S, nis, accepted
