"""Reference Kalman kernels: a Python loop over the K runs, each step computed by filterpy 2.0.

Which filterpy routine computes what (filterpy 2.0.0, ``filterpy/kalman``):

- predict: the functional ``filterpy.kalman.predict(x, P, F, Q)`` (x = F x, P = F P Fᵀ + Q).
  With ``propagated_mean`` the scheme's mean replaces filterpy's F x; P is then symmetrised here.
- joint update: ``ExtendedKalmanFilter.update(z, HJacobian, Hx, R, residual=...)`` (EKF.py), which
  computes S = H P Hᵀ + R, K = P Hᵀ S⁻¹ (``linalg.inv``), x += K y and the Joseph form
  P = (I − K H) P (I − K H)ᵀ + K R Kᵀ. ``HJacobian`` returns the given H, ``Hx`` returns the
  given ``predicted_measurement`` (default H x), and the ``residual`` hook is ``z − h`` with the
  angle components wrapped to (-π, π]. NIS is filterpy's ``mahalanobis`` squared. A run is
  gated out by discarding the scratch filter's posterior and keeping the prior.
- sequential update: ``KalmanFilter.update_sequential(i, z_i)`` (kalman_filter.py) per scalar
  component, which uses the Joseph form too. filterpy's scalar residual is ``z_i − H_i x``; to
  linearise once at the prior (base module docstring) this backend passes the pseudo-measurement
  ``z_i = r_i + H_i x⁻`` with r = wrap(z − h) the joint residual, so filterpy's residual becomes
  ``r_i − H_i (x − x⁻)``. P is symmetrised after each scalar step, as in the numpy backend. The
  reported innovation, S and NIS (and the gate) come from the joint filterpy update above.

This backend is the slow, obviously-correct reference the numpy backend is tested against.
filterpy is imported when a kernel first runs, not with this module: it imports ``scipy.stats``
(≈ 0.8 s), which every ``fusion-arch`` process would otherwise pay.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from fusion_arch.angles import wrap_angle

if TYPE_CHECKING:
    from filterpy.kalman import ExtendedKalmanFilter
from fusion_arch.filters.base import (
    KalmanBackend,
    MeasurementProblem,
    UpdateResult,
    inactive_result,
    per_run,
    symmetrise,
)

__all__ = ["FilterpyBackend"]


class FilterpyBackend(KalmanBackend):
    """filterpy implementation of :class:`~fusion_arch.filters.base.KalmanBackend`, loops over K."""

    @property
    def name(self) -> str:
        return "filterpy"

    def _predict(
        self,
        x: np.ndarray,
        P: np.ndarray,
        F: np.ndarray,
        Q: np.ndarray,
        propagated_mean: np.ndarray | None,
    ) -> tuple[np.ndarray, np.ndarray]:
        from filterpy.kalman import predict as filterpy_predict

        x_out, P_out = np.empty_like(x), np.empty_like(P)
        for run in range(x.shape[0]):
            x_run, P_run = filterpy_predict(x[run], P[run], F=per_run(F, run), Q=per_run(Q, run))
            x_out[run] = x_run if propagated_mean is None else propagated_mean[run]
            P_out[run] = symmetrise(P_run)
        return x_out, P_out

    def _update(self, problem: MeasurementProblem) -> UpdateResult:
        x, P, y, S, nis, accepted = inactive_result(problem)
        for run in np.flatnonzero(problem.active):
            ekf = _joint_update(problem, run)
            y[run], S[run], nis[run] = ekf.y, ekf.S, ekf.mahalanobis**2
            accepted[run] = _passes_gate(problem, nis[run])
            if accepted[run] and problem.consider:
                x[run], P[run] = _consider_update(problem, run, ekf.K, ekf.y)
            elif accepted[run]:
                x[run], P[run] = ekf.x, symmetrise(ekf.P)
        return UpdateResult(x, P, y, S, nis, accepted)

    def _update_sequential(self, problem: MeasurementProblem) -> UpdateResult:
        x, P, y, S, nis, accepted = inactive_result(problem)
        for run in np.flatnonzero(problem.active):
            ekf = _joint_update(problem, run)
            y[run], S[run], nis[run] = ekf.y, ekf.S, ekf.mahalanobis**2
            accepted[run] = _passes_gate(problem, nis[run])
            if accepted[run]:
                x[run], P[run] = _sequential_update(problem, run, residual=ekf.y)
        return UpdateResult(x, P, y, S, nis, accepted)


def _passes_gate(problem: MeasurementProblem, nis: float) -> bool:
    return problem.gate_threshold is None or bool(nis <= problem.gate_threshold)


def _wrapped_residual(angle_components: tuple[int, ...]):
    """filterpy ``residual`` hook: z − h with the angle components wrapped to (-π, π]."""
    angles = list(angle_components)

    def residual(z: np.ndarray, h: np.ndarray) -> np.ndarray:
        y = np.subtract(z, h)
        if angles:
            y[angles] = wrap_angle(y[angles])
        return y

    return residual


def _joint_update(problem: MeasurementProblem, run: int) -> ExtendedKalmanFilter:
    """A scratch filterpy EKF holding run ``run``'s prior, after one joint update."""
    from filterpy.kalman import ExtendedKalmanFilter

    n, m = problem.state_dim, problem.measurement_dim
    H = per_run(problem.measurement_matrix, run)
    h = problem.predicted_measurement
    ekf = ExtendedKalmanFilter(dim_x=n, dim_z=m)
    ekf.x = problem.mean[run].copy()
    ekf.P = problem.covariance[run].copy()
    ekf.update(
        problem.measurement[run],
        HJacobian=lambda _state: H,
        Hx=(lambda state: H @ state) if h is None else (lambda _state: h[run]),
        R=per_run(problem.measurement_noise_covariance, run),
        residual=_wrapped_residual(problem.angle_components),
    )
    return ekf


def _consider_update(
    problem: MeasurementProblem, run: int, gain: np.ndarray, residual: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Schmidt update of one run from filterpy's optimal gain: consider rows of K zeroed, then
    x = x⁻ + K y and the Joseph form (I − K H) P (I − K H)ᵀ + K R Kᵀ."""
    gain = np.array(gain, dtype=np.float64).reshape(problem.state_dim, -1)
    gain[list(problem.consider)] = 0.0
    H = per_run(problem.measurement_matrix, run)
    R = per_run(problem.measurement_noise_covariance, run)
    factor = np.eye(problem.state_dim) - gain @ H
    P = factor @ problem.covariance[run] @ factor.T + gain @ R @ gain.T
    return problem.mean[run] + gain @ np.ravel(residual), symmetrise(P)


def _sequential_update(
    problem: MeasurementProblem, run: int, residual: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """filterpy ``update_sequential`` over the scalar components of one run (see module notes)."""
    from filterpy.kalman import KalmanFilter

    n, m = problem.state_dim, problem.measurement_dim
    H = per_run(problem.measurement_matrix, run)
    x_prior = problem.mean[run]
    kf = KalmanFilter(dim_x=n, dim_z=m)
    kf.x = x_prior.reshape(n, 1).copy()
    kf.P = problem.covariance[run].copy()
    kf.H = H.copy()
    kf.R = per_run(problem.measurement_noise_covariance, run).copy()
    pseudo_measurement = residual + H @ x_prior
    for component in range(m):
        kf.update_sequential(component, pseudo_measurement[component])
        kf.P = symmetrise(kf.P)
    return kf.x[:, 0], kf.P
