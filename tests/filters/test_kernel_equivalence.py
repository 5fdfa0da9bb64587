"""The numpy and filterpy kernels give the same answer, by several routes (docs/architecture.md §5, §9).

Random well-conditioned problems: n = 15, m ∈ {1, 2, 3}, K = 20, per-run F, Q, H, R with Q, R, P
symmetric positive definite. Agreement is measured relative to the largest entry of the reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from fusion_arch.filters import FilterpyBackend, KalmanBackend, NumpyBackend, UpdateResult

STATE_DIM = 15
RUNS = 20
MEASUREMENT_DIMS = (1, 2, 3)
RESULT_FIELDS = ("mean", "covariance", "innovation", "innovation_covariance", "nis")


@dataclass
class Problem:
    x: np.ndarray
    P: np.ndarray
    F: np.ndarray
    Q: np.ndarray
    z: np.ndarray
    H: np.ndarray
    R: np.ndarray
    h: np.ndarray  # an EKF predicted measurement, deliberately not H x


def _spd(rng: np.random.Generator, runs: int, dim: int, scale: float) -> np.ndarray:
    A = rng.standard_normal((runs, dim, dim))
    M = scale * (A @ np.swapaxes(A, 1, 2) / dim + np.eye(dim))
    return 0.5 * (M + np.swapaxes(M, 1, 2))


def make_problem(m: int, seed: int, diagonal_noise: bool = False, runs: int = RUNS) -> Problem:
    rng = np.random.default_rng(seed)
    n = STATE_DIM
    x = rng.standard_normal((runs, n))
    P = _spd(rng, runs, n, 1.0)
    H = rng.standard_normal((runs, m, n)) / np.sqrt(n)
    if diagonal_noise:
        R = rng.uniform(0.2, 2.0, (runs, m))[:, :, None] * np.eye(m)
    else:
        R = _spd(rng, runs, m, 0.5)
    S = H @ P @ np.swapaxes(H, 1, 2) + R
    # innovations of very different sizes, so that a gate both accepts and rejects
    spread = np.linspace(0.2, 3.0, runs)[:, None]
    noise = np.einsum("kij,kj->ki", np.linalg.cholesky(S), spread * rng.standard_normal((runs, m)))
    return Problem(
        x=x,
        P=P,
        F=np.eye(n) + 0.1 * rng.standard_normal((runs, n, n)),
        Q=_spd(rng, runs, n, 0.1),
        z=np.einsum("kij,kj->ki", H, x) + noise,
        H=H,
        R=R,
        h=np.einsum("kij,kj->ki", H, x) + 0.3 * rng.standard_normal((runs, m)),
    )


def assert_relative_close(actual: np.ndarray, reference: np.ndarray, tolerance: float) -> None:
    """Same NaN pattern, and max |actual − reference| ≤ tolerance · max |reference|."""
    actual, reference = np.asarray(actual), np.asarray(reference)
    assert actual.shape == reference.shape
    np.testing.assert_array_equal(np.isnan(actual), np.isnan(reference))
    finite = ~np.isnan(reference)
    if not finite.any():
        return
    scale = np.max(np.abs(reference[finite]))
    error = np.max(np.abs(actual[finite] - reference[finite]))
    assert error <= tolerance * scale, f"relative error {error / scale:.3e} > {tolerance:.0e}"


def assert_results_close(actual: UpdateResult, reference: UpdateResult, tolerance: float) -> None:
    for field in RESULT_FIELDS:
        assert_relative_close(getattr(actual, field), getattr(reference, field), tolerance)
    np.testing.assert_array_equal(actual.accepted, reference.accepted)


NUMPY = NumpyBackend()
FILTERPY = FilterpyBackend()

UPDATE_OPTIONS = {
    "plain": {},
    "active_mask": {"active": np.arange(RUNS) % 3 != 1},
    "angles": {"angle_components": (0,), "wrap_offset": True},
    "gated": {"gate_probability": 0.9},
    "ekf_all": {
        "predicted": True,
        "angle_components": (0,),
        "gate_probability": 0.9,
        "active": np.arange(RUNS) % 4 != 0,
        "wrap_offset": True,
    },
}


def _call_update(
    backend: KalmanBackend, method: str, problem: Problem, options: dict
) -> UpdateResult:
    options = dict(options)
    z = problem.z.copy()
    if options.pop("wrap_offset", False):
        # move the angle component by whole turns and a bit: only wrapping makes it small again
        z[:, 0] += np.where(np.arange(len(z)) % 2 == 0, 6.0 * np.pi, -4.0 * np.pi) + 3.0
    if options.pop("predicted", False):
        options["predicted_measurement"] = problem.h
    kernel = getattr(backend, method)
    return kernel(problem.x, problem.P, z, problem.H, problem.R, **options)


@pytest.mark.parametrize("m", MEASUREMENT_DIMS)
def test_predict_numpy_equals_filterpy(m: int) -> None:
    problem = make_problem(m, seed=10 + m)
    x_np, P_np = NUMPY.predict(problem.x, problem.P, problem.F, problem.Q)
    x_fp, P_fp = FILTERPY.predict(problem.x, problem.P, problem.F, problem.Q)
    assert_relative_close(x_np, x_fp, 1e-9)
    assert_relative_close(P_np, P_fp, 1e-9)
    np.testing.assert_array_equal(P_np, np.swapaxes(P_np, 1, 2))


def test_predict_with_propagated_mean_keeps_it_and_covariance() -> None:
    problem = make_problem(2, seed=3)
    propagated = problem.x + 1.5
    for backend in (NUMPY, FILTERPY):
        x, P = backend.predict(problem.x, problem.P, problem.F, problem.Q, propagated)
        _, P_linear = backend.predict(problem.x, problem.P, problem.F, problem.Q)
        np.testing.assert_array_equal(x, propagated)
        np.testing.assert_array_equal(P, P_linear)


@pytest.mark.parametrize("m", MEASUREMENT_DIMS)
@pytest.mark.parametrize("case", sorted(UPDATE_OPTIONS))
def test_update_numpy_equals_filterpy(m: int, case: str) -> None:
    problem = make_problem(m, seed=100 + m)
    result_np = _call_update(NUMPY, "update", problem, UPDATE_OPTIONS[case])
    result_fp = _call_update(FILTERPY, "update", problem, UPDATE_OPTIONS[case])
    assert_results_close(result_np, result_fp, 1e-9)


@pytest.mark.parametrize("m", MEASUREMENT_DIMS)
@pytest.mark.parametrize("case", sorted(UPDATE_OPTIONS))
def test_sequential_numpy_equals_filterpy(m: int, case: str) -> None:
    problem = make_problem(m, seed=200 + m, diagonal_noise=True)
    result_np = _call_update(NUMPY, "update_sequential", problem, UPDATE_OPTIONS[case])
    result_fp = _call_update(FILTERPY, "update_sequential", problem, UPDATE_OPTIONS[case])
    assert_results_close(result_np, result_fp, 1e-9)


def test_sequential_rows_without_data_in_some_runs_equal_filterpy() -> None:
    """Rows zero in H for some runs only (a compass sample one run dropped, or a row no run has):
    the compiled loop skips them per run (zero gain) and still equals filterpy's full steps."""
    problem = make_problem(3, seed=250, diagonal_noise=True)
    H = problem.H.copy()
    H[::2, 1, :] = 0.0  # row 1: no data in every other run
    H[:, 2, :] = 0.0  # row 2: no data in any run
    problem.H = H
    result_np = _call_update(NUMPY, "update_sequential", problem, {})
    result_fp = _call_update(FILTERPY, "update_sequential", problem, {})
    assert_results_close(result_np, result_fp, 1e-9)
    single = _call_update(
        NUMPY, "update_sequential", make_problem(3, seed=250, diagonal_noise=True), {}
    )
    assert not np.allclose(result_np.mean, single.mean)  # the dropped rows did matter


@pytest.mark.parametrize("backend", [NUMPY, FILTERPY], ids=lambda b: b.name)
@pytest.mark.parametrize("m", MEASUREMENT_DIMS)
@pytest.mark.parametrize("case", sorted(UPDATE_OPTIONS))
def test_sequential_equals_joint_update(backend: KalmanBackend, m: int, case: str) -> None:
    problem = make_problem(m, seed=300 + m, diagonal_noise=True)
    joint = _call_update(backend, "update", problem, UPDATE_OPTIONS[case])
    sequential = _call_update(backend, "update_sequential", problem, UPDATE_OPTIONS[case])
    assert_results_close(sequential, joint, 1e-10)


def test_gated_case_both_accepts_and_rejects() -> None:
    """The 'gated' cases above are meaningful: at p = 0.9 some runs pass and some fail."""
    for m in MEASUREMENT_DIMS:
        accepted = _call_update(
            NUMPY, "update", make_problem(m, 100 + m), {"gate_probability": 0.9}
        )
        assert 0 < accepted.accepted.sum() < RUNS


def test_angle_components_are_wrapped() -> None:
    problem = make_problem(3, seed=5)
    result = _call_update(NUMPY, "update", problem, UPDATE_OPTIONS["angles"])
    unwrapped = problem.z[:, 0] - np.einsum("kj,kj->k", problem.H[:, 0], problem.x)
    wrapped = result.innovation[:, 0]
    assert np.all((wrapped > -np.pi) & (wrapped <= np.pi))
    turns = (wrapped - unwrapped - 3.0) / (2.0 * np.pi)
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-12)
    # the other components are not wrapped
    np.testing.assert_allclose(
        result.innovation[:, 1:],
        problem.z[:, 1:] - np.einsum("kij,kj->ki", problem.H[:, 1:], problem.x),
        rtol=0,
        atol=1e-12,
    )


@pytest.mark.parametrize("backend", [NUMPY, FILTERPY], ids=lambda b: b.name)
@pytest.mark.parametrize("method", ["update", "update_sequential"])
def test_inactive_runs_untouched_even_with_nan_rows(backend: KalmanBackend, method: str) -> None:
    problem = make_problem(2, seed=9, diagonal_noise=True)
    active = np.arange(RUNS) % 2 == 0
    z, H, R = problem.z.copy(), problem.H.copy(), problem.R.copy()
    z[~active], H[~active] = np.nan, np.nan
    R[~active] = np.nan  # not even diagonal: inactive rows may hold anything
    result = getattr(backend, method)(problem.x, problem.P, z, H, R, active=active)
    np.testing.assert_array_equal(result.mean[~active], problem.x[~active])
    np.testing.assert_array_equal(result.covariance[~active], problem.P[~active])
    assert np.isnan(result.nis[~active]).all() and np.isnan(result.innovation[~active]).all()
    assert not result.accepted[~active].any()
    assert result.accepted[active].all() and np.isfinite(result.covariance).all()
    assert not np.allclose(result.mean[active], problem.x[active])


@pytest.mark.parametrize("backend", [NUMPY, FILTERPY], ids=lambda b: b.name)
@pytest.mark.parametrize("method", ["update", "update_sequential"])
def test_batched_equals_single_runs(backend: KalmanBackend, method: str) -> None:
    problem = make_problem(3, seed=21, diagonal_noise=True)
    options = {
        "angle_components": (1,),
        "gate_probability": 0.9,
        "predicted_measurement": problem.h,
    }
    batched = getattr(backend, method)(
        problem.x, problem.P, problem.z, problem.H, problem.R, **options
    )
    x_pred, P_pred = backend.predict(problem.x, problem.P, problem.F, problem.Q)
    for run in range(RUNS):
        one = slice(run, run + 1)
        single = getattr(backend, method)(
            problem.x[one],
            problem.P[one],
            problem.z[one],
            problem.H[one],
            problem.R[one],
            angle_components=(1,),
            gate_probability=0.9,
            predicted_measurement=problem.h[one],
        )
        for field in RESULT_FIELDS:
            assert_relative_close(getattr(single, field)[0], getattr(batched, field)[run], 1e-12)
        assert single.accepted[0] == batched.accepted[run]
        x_one, P_one = backend.predict(
            problem.x[one], problem.P[one], problem.F[one], problem.Q[one]
        )
        assert_relative_close(x_one[0], x_pred[run], 1e-12)
        assert_relative_close(P_one[0], P_pred[run], 1e-12)


@pytest.mark.parametrize("backend", [NUMPY, FILTERPY], ids=lambda b: b.name)
def test_shared_matrices_equal_per_run_copies(backend: KalmanBackend) -> None:
    problem = make_problem(2, seed=4, diagonal_noise=True)
    F, Q, H, R = problem.F[0], problem.Q[0], problem.H[0], problem.R[0]
    tile = lambda a: np.broadcast_to(a, (RUNS, *a.shape))  # noqa: E731
    shared = backend.predict(problem.x, problem.P, F, Q)
    per_run = backend.predict(problem.x, problem.P, tile(F), tile(Q))
    for a, b in zip(shared, per_run, strict=True):
        assert_relative_close(a, b, 1e-12)
    for method in ("update", "update_sequential"):
        shared_result = getattr(backend, method)(problem.x, problem.P, problem.z, H, R)
        per_run_result = getattr(backend, method)(problem.x, problem.P, problem.z, tile(H), tile(R))
        assert_results_close(shared_result, per_run_result, 1e-12)


def test_update_result_aliases() -> None:
    problem = make_problem(1, seed=2)
    result = NUMPY.update(problem.x, problem.P, problem.z, problem.H, problem.R)
    assert result.x is result.mean and result.P is result.covariance
    assert result.mean.shape == (RUNS, STATE_DIM) and result.innovation_covariance.shape == (
        RUNS,
        1,
        1,
    )


@pytest.mark.parametrize("m", MEASUREMENT_DIMS)
def test_update_rows_numpy_equals_filterpy_and_sequential(m: int) -> None:
    """The schemes' route (innovations and row variances given): the numpy backend's direct path
    equals filterpy's (the base class's R-forming default) and its own update_sequential with
    R = diag(variances), h = z − y; a per-run and a shared H."""
    problem = make_problem(m, seed=300 + m, diagonal_noise=True)
    innovation = problem.z - problem.h
    variances = np.diagonal(problem.R, axis1=1, axis2=2).copy()
    variances[3, 0] = 1.0  # a row without data: zero H, variance 1
    H = problem.H.copy()
    H[3, 0] = 0.0
    for matrix in (H, H[0]):
        args = (problem.x, problem.P, innovation, matrix, variances)
        rows_np = NUMPY.update_rows(*args)
        rows_fp = FILTERPY.update_rows(*args)
        assert_results_close(rows_np, rows_fp, 1e-9)
        R = variances[:, :, None] * np.eye(m)
        sequential = NUMPY.update_sequential(
            problem.x,
            problem.P,
            innovation,
            matrix,
            R,
            predicted_measurement=np.zeros_like(innovation),
        )
        assert_results_close(rows_np, sequential, 1e-12)
        assert rows_np.accepted.all()


def test_update_rows_rejects_mis_shaped_variances() -> None:
    problem = make_problem(2, seed=5, diagonal_noise=True)
    with pytest.raises(ValueError, match=r"variances must have shape \(20, 2\)"):
        NUMPY.update_rows(problem.x, problem.P, problem.z, problem.H, np.ones((20, 3)))
