"""Vectorised numpy Kalman kernels: all K Monte Carlo runs in one pass of batched linear algebra.

Same maths as :mod:`fusion_arch.filters.base` (Kalman 1960; Joseph form after Bucy & Joseph 1968 /
Simon 2006 §5.1; sequential scalar processing after Simon 2006 §7.1; NIS gate after Bar-Shalom,
Li & Kirubarajan 2001 §5.4), written with ``matmul`` / ``einsum`` over the leading K axis.

Implementation notes:

- The Joseph product is evaluated by associativity, ``A = P − K (H P)`` (= (I − K H) P) and
  ``P⁺ = A − (A Hᵀ) Kᵀ + K R Kᵀ`` (= A (I − K H)ᵀ + K R Kᵀ): the factored product filterpy
  evaluates with I − K H formed explicitly, here at O(n² m) per run instead of O(n³).
- The joint update runs in a compiled loop over runs (:func:`.compiled.joint_update`, numba):
  the gain and the NIS from one Gaussian elimination (partial pivoting) of S against
  [H P | y], then the Joseph product above. Batched numpy, with an explicit ``np.linalg.inv(S)``
  (as accurate as a solve on well-conditioned S, ≈ 3e-16, but not on a near-singular one: the
  ideal grade's 0.04° heading loss, ``tests/schemes/test_scheme_backends.py``), made a dozen
  (K, n, n) temporaries per update; ``tests/filters/test_compiled_kernels.py`` holds that
  batched route as the second one the compiled loop is tested equal to (round-off), and
  ``tests/benchmarks/test_bench_kernels.py::test_bench_joint_update`` times the two in the same
  run (``test_bench_innovation_solve`` still times inv against solve and Cholesky).
- The sequential update's loop over runs and rows is compiled (:mod:`.compiled`, numba): at
  K = 1 the numpy loop cost a dozen small array calls per row, at K = 100 its (K, n, n)
  temporaries. It skips a run's scalar rows that are zero in H (rows without data: a dropped
  compass sample, a missing stream), whose step has zero gain and would only symmetrise P. It
  agrees with the former numpy row loop to ≈ 1e-16 relative (einsum sums in its own order).
- Its joint statistics — S = H P Hᵀ + R and the NIS it reports and gates on — come from the
  same compiled module (Gaussian elimination on S, no inverse), equal to the inverse route of
  the joint update to round-off (``tests/filters/test_compiled_kernels.py``); timed against it
  in the same run by ``test_bench_joint_statistics`` (n = 19, m = 4: 0.16× at K = 1, 0.64× at
  K = 100, minimum times). A compiled F P Fᵀ over the non-zero entries of F (the error-state
  transitions are mostly identity and zeros) was tried for the prediction and not kept: at
  K = 100 it only matched batched BLAS (0.95×), at K = 1 it saved 4 µs of 15.
- Runs that are not active are dropped before any arithmetic (NaN rows in their measurements are
  never touched) and scattered back unchanged.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.filters.base import (
    KalmanBackend,
    MeasurementProblem,
    UpdateResult,
    _check_array,
    _check_matrix,
    _check_state,
    check_rows,
    diagonal_covariance,
    inactive_result,
    symmetrise,
)

__all__ = ["NumpyBackend"]


class NumpyBackend(KalmanBackend):
    """Batched numpy implementation of :class:`~fusion_arch.filters.base.KalmanBackend`."""

    @property
    def name(self) -> str:
        return "numpy"

    def prepare(self) -> None:
        """Load (or compile) the sequential update's compiled loop once per process."""
        from fusion_arch.filters.compiled import warm_up

        warm_up()

    def _predict(
        self,
        x: np.ndarray,
        P: np.ndarray,
        F: np.ndarray,
        Q: np.ndarray,
        propagated_mean: np.ndarray | None,
    ) -> tuple[np.ndarray, np.ndarray]:
        if propagated_mean is None:
            x_prior = np.einsum("...ij,...j->...i", F, x)
        else:
            x_prior = propagated_mean.copy()
        P_prior = symmetrise(F @ P @ np.swapaxes(F, -1, -2) + Q)
        return x_prior, P_prior

    def _update(self, problem: MeasurementProblem) -> UpdateResult:
        return _scatter(problem, _joint_kernel)

    def update_rows(
        self,
        mean: np.ndarray,
        covariance: np.ndarray,
        innovation: np.ndarray,
        measurement_matrix: np.ndarray,
        variances: np.ndarray,
    ) -> UpdateResult:
        """:meth:`KalmanBackend.update_rows` straight into the compiled statistics and rows (no
        R to form and check, no residual, no run selection: every run is active)."""
        from fusion_arch.filters.compiled import joint_statistics, rows_arguments, sequential_rows

        x, P = _check_state(mean, covariance)
        runs, n = x.shape
        y = check_rows("innovation", innovation, runs)
        m = y.shape[1]
        H = _check_matrix("measurement_matrix", measurement_matrix, runs, (m, n))
        r = _check_array("variances", variances, (runs, m))
        x, P, y, H, r = rows_arguments(x, P, y, _per_run(H, runs), r)
        S, nis = joint_statistics(P, H, diagonal_covariance(r), y)
        x_post, P_post = sequential_rows(x, P, y, H, r)
        return UpdateResult(x_post, P_post, y.copy(), S, nis, np.ones(runs, dtype=bool))

    def _update_sequential(self, problem: MeasurementProblem) -> UpdateResult:
        return _scatter(problem, _sequential_kernel)


def _per_run(matrix: np.ndarray, runs: int) -> np.ndarray:
    """A shared (a, b) model matrix repeated for each of ``runs``; a per-run one (K, a, b) as it
    is (not a read-only broadcast view: the compiled kernels take writable arrays)."""
    return matrix if matrix.ndim == 3 else np.repeat(matrix[None], runs, axis=0)


Kernel = Callable[[MeasurementProblem], tuple[np.ndarray, ...]]


def _scatter(problem: MeasurementProblem, kernel: Kernel) -> UpdateResult:
    """Run ``kernel`` on the active runs only and write its results into full-size outputs."""
    if problem.active.all():
        return UpdateResult(*kernel(problem))
    outputs = inactive_result(problem)
    selected = np.flatnonzero(problem.active)
    if selected.size:
        for full, part in zip(outputs, kernel(_take(problem, selected)), strict=True):
            full[selected] = part
    return UpdateResult(*outputs)


def _take(problem: MeasurementProblem, selected: np.ndarray) -> MeasurementProblem:
    """The sub-problem of the selected runs (shared model matrices stay shared)."""

    def rows(array: np.ndarray | None, batched_ndim: int) -> np.ndarray | None:
        if array is None or array.ndim < batched_ndim:
            return array
        return array[selected]

    return MeasurementProblem(
        mean=problem.mean[selected],
        covariance=problem.covariance[selected],
        measurement=problem.measurement[selected],
        measurement_matrix=rows(problem.measurement_matrix, 3),
        measurement_noise_covariance=rows(problem.measurement_noise_covariance, 3),
        predicted_measurement=rows(problem.predicted_measurement, 2),
        active=problem.active[selected],
        angle_components=problem.angle_components,
        gate_threshold=problem.gate_threshold,
        consider=problem.consider,
    )


def _residual(problem: MeasurementProblem) -> np.ndarray:
    """Joint innovation y = z − h (h = H x by default), angle components wrapped."""
    h = problem.predicted_measurement
    if h is None:
        h = np.einsum("...ij,...j->...i", problem.measurement_matrix, problem.mean)
    y = problem.measurement - h
    if problem.angle_components:
        angles = list(problem.angle_components)
        y[:, angles] = wrap_angle(y[:, angles])
    return y


def _accepted(problem: MeasurementProblem, nis: np.ndarray) -> np.ndarray:
    if problem.gate_threshold is None:
        return np.ones(problem.runs, dtype=bool)
    return nis <= problem.gate_threshold


def _keep_rejected(
    problem: MeasurementProblem, accepted: np.ndarray, x: np.ndarray, P: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    if accepted.all():
        return x, P
    return (
        np.where(accepted[:, None], x, problem.mean),
        np.where(accepted[:, None, None], P, problem.covariance),
    )


def _joint_kernel(problem: MeasurementProblem) -> tuple[np.ndarray, ...]:
    """Joint update of all (active) runs: gain Kᵀ = S⁻¹ H P, Joseph covariance, in the compiled
    loop over runs (:func:`fusion_arch.filters.compiled.joint_update`)."""
    from fusion_arch.filters.compiled import joint_update, rows_arguments

    y = _residual(problem)
    runs, n = problem.runs, problem.state_dim
    consider = np.zeros(n, dtype=bool)
    consider[list(problem.consider)] = True
    gated = problem.gate_threshold is not None
    x, P, S, nis, accepted = joint_update(
        *rows_arguments(
            problem.mean,
            problem.covariance,
            y,
            _per_run(problem.measurement_matrix, runs),
            _per_run(problem.measurement_noise_covariance, runs),
        ),
        consider,
        gated,
        float(problem.gate_threshold) if gated else 0.0,
    )
    return x, P, y, S, nis, accepted


def _sequential_kernel(problem: MeasurementProblem) -> tuple[np.ndarray, ...]:
    """Scalar-by-scalar update linearised at the prior (the compiled loop of
    :func:`fusion_arch.filters.compiled.sequential_rows`); diagnostics and gate from the joint
    NIS."""
    # imported here: numba's import (≈ 0.5 s) is paid only by a process that filters
    from fusion_arch.filters.compiled import joint_statistics, rows_arguments, sequential_rows

    y = _residual(problem)
    P, H, R, y = rows_arguments(
        problem.covariance,
        _per_run(problem.measurement_matrix, problem.runs),
        _per_run(problem.measurement_noise_covariance, problem.runs),
        y,
    )
    S, nis = joint_statistics(P, H, R, y)
    x, P = sequential_rows(
        *rows_arguments(problem.mean, P, y, H, np.diagonal(R, axis1=-2, axis2=-1))
    )
    accepted = _accepted(problem, nis)
    x, P = _keep_rejected(problem, accepted, x, P)
    return x, P, y, S, nis, accepted
