"""Cost of one Kalman step (predict + joint update), n = 15, m = 3, per-run F, Q, H, R.

Run on demand: ``python -m pytest tests/benchmarks/test_bench_kernels.py --benchmark-enable``.
Compare per-run cost: mean time / K (``extra_info['runs']``). The filterpy reference loops over K
in Python, so its per-run cost is flat in K; the numpy backend amortises the call overhead.
"""

from __future__ import annotations

import numpy as np
import pytest
from kalman_support import batched_joint_update

from fusion_arch.filters import make_backend
from fusion_arch.filters.compiled import (
    joint_statistics,
    joint_update,
    rows_arguments,
    sequential_rows,
)

STATE_DIM, MEASUREMENT_DIM = 15, 3


def _step_inputs(runs: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(runs)
    n, m = STATE_DIM, MEASUREMENT_DIM
    A = rng.standard_normal((runs, n, n))
    P = A @ np.swapaxes(A, 1, 2) / n + np.eye(n)
    P = 0.5 * (P + np.swapaxes(P, 1, 2))
    F = np.eye(n) + 0.01 * rng.standard_normal((runs, n, n))
    Q = np.broadcast_to(1e-3 * np.eye(n), (runs, n, n)).copy()
    H = rng.standard_normal((runs, m, n)) / np.sqrt(n)
    R = np.broadcast_to(0.1 * np.eye(m), (runs, m, m)).copy()
    x = rng.standard_normal((runs, n))
    z = rng.standard_normal((runs, m))
    return x, P, F, Q, z, H, R


@pytest.mark.benchmark_case
@pytest.mark.parametrize(
    ("backend_name", "runs"),
    [("numpy", 1000), ("numpy", 1), ("filterpy", 1), ("filterpy", 100)],
    ids=["numpy-K1000", "numpy-K1", "filterpy-K1", "filterpy-K100"],
)
def test_bench_predict_update_step(benchmark, backend_name: str, runs: int) -> None:
    backend = make_backend(backend_name)
    x, P, F, Q, z, H, R = _step_inputs(runs)

    def step():
        x_prior, P_prior = backend.predict(x, P, F, Q)
        return backend.update(x_prior, P_prior, z, H, R)

    benchmark.group = "kalman step n=15 m=3"
    benchmark.extra_info["runs"] = runs
    result = benchmark(step)
    assert result.accepted.all() and result.covariance.shape == (runs, STATE_DIM, STATE_DIM)


def _innovation_system(runs: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(m)
    A = rng.standard_normal((runs, m, m))
    S = A @ np.swapaxes(A, 1, 2) + m * np.eye(m)
    rhs = rng.standard_normal((runs, m, STATE_DIM + 1))
    return S, rhs


def _cholesky_solve(S: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    L = np.linalg.cholesky(S)
    return np.linalg.solve(np.swapaxes(L, 1, 2), np.linalg.solve(L, rhs))


SOLVERS = {
    "inv": lambda S, rhs: np.linalg.inv(S) @ rhs,
    "solve": np.linalg.solve,
    "cholesky": _cholesky_solve,
}


@pytest.mark.benchmark_case
@pytest.mark.parametrize("m", [2, 3, 4])
@pytest.mark.parametrize("solver", sorted(SOLVERS))
def test_bench_innovation_solve(benchmark, solver: str, m: int) -> None:
    """S⁻¹ [H P | y] for K = 1000 runs: the choice documented in filters/numpy_backend.py."""
    S, rhs = _innovation_system(1000, m)
    benchmark.group = f"innovation solve m={m} K=1000"
    result = benchmark(SOLVERS[solver], S, rhs)
    np.testing.assert_allclose(S @ result, rhs, atol=1e-10)


def _numpy_row_loop(
    x_prior: np.ndarray, P: np.ndarray, y: np.ndarray, H: np.ndarray, r: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The sequential rows as a batched numpy loop over rows (the kernel before
    ``filters/compiled.py``): the baseline the compiled loop is timed against in the same run."""
    x, P = x_prior.copy(), P.copy()
    for k in range(y.shape[1]):
        row, variance = H[:, k, :], r[:, k]
        y_k = y[:, k] - np.einsum("kj,kj->k", row, x - x_prior)
        Ph = np.einsum("kij,kj->ki", P, row)
        gain = Ph / (np.einsum("kj,kj->k", row, Ph) + variance)[:, None]
        x = x + gain * y_k[:, None]
        A = P - gain[:, :, None] * np.einsum("kj,kji->ki", row, P)[:, None, :]
        Ah = np.einsum("kij,kj->ki", A, row)
        P = A - Ah[:, :, None] * gain[:, None, :]
        P = P + variance[:, None, None] * gain[:, :, None] * gain[:, None, :]
        P = 0.5 * (P + np.swapaxes(P, 1, 2))
    return x, P


SEQUENTIAL = {"compiled": sequential_rows, "numpy_rows": _numpy_row_loop}


@pytest.mark.benchmark_case
@pytest.mark.parametrize("runs", [1, 100])
@pytest.mark.parametrize("loop", sorted(SEQUENTIAL))
def test_bench_sequential_rows(benchmark, loop: str, runs: int) -> None:
    """The sequential update's row loop, n = 20 (the direct filter's state), m = 6 rows."""
    rng = np.random.default_rng(runs)
    n, m = 20, 6
    A = rng.standard_normal((runs, n, n))
    P = A @ np.swapaxes(A, 1, 2) / n + np.eye(n)
    P = 0.5 * (P + np.swapaxes(P, 1, 2))
    x = rng.standard_normal((runs, n))
    y = rng.standard_normal((runs, m))
    H = rng.standard_normal((runs, m, n)) / np.sqrt(n)
    r = rng.uniform(0.1, 1.0, (runs, m))
    benchmark.group = f"sequential rows n=20 m=6 K={runs}"
    x_post, P_post = benchmark(SEQUENTIAL[loop], x, P, y, H, r)
    x_ref, P_ref = _numpy_row_loop(x, P, y, H, r)
    np.testing.assert_allclose(x_post, x_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(P_post, P_ref, rtol=0, atol=1e-12)


def _inverse_statistics(
    P: np.ndarray, H: np.ndarray, R: np.ndarray, y: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """S and the NIS by the joint update's route (numpy_backend._innovation_statistics): the
    baseline the compiled elimination is timed against in the same run."""
    HP = H @ P
    S = HP @ np.swapaxes(H, 1, 2) + R
    solution = np.linalg.inv(S) @ np.concatenate([HP, y[:, :, None]], axis=2)
    return S, np.einsum("km,km->k", y, solution[:, :, -1])


STATISTICS = {"compiled": joint_statistics, "inverse": _inverse_statistics}


@pytest.mark.benchmark_case
@pytest.mark.parametrize("runs", [1, 100])
@pytest.mark.parametrize("route", sorted(STATISTICS))
def test_bench_joint_statistics(benchmark, route: str, runs: int) -> None:
    """The sequential update's joint S and NIS, n = 19 (the indirect schemes' state), m = 4."""
    rng = np.random.default_rng(runs)
    n, m = 19, 4
    A = rng.standard_normal((runs, n, n))
    P = A @ np.swapaxes(A, 1, 2) / n + np.eye(n)
    H = rng.standard_normal((runs, m, n)) / np.sqrt(n)
    R = np.repeat(0.1 * np.eye(m)[None], runs, axis=0)
    y = rng.standard_normal((runs, m))
    benchmark.group = f"joint statistics n=19 m=4 K={runs}"
    S, nis = benchmark(STATISTICS[route], *rows_arguments(P, H, R, y))
    S_ref, nis_ref = _inverse_statistics(P, H, R, y)
    np.testing.assert_allclose(S, S_ref, rtol=0, atol=1e-13 * np.abs(S_ref).max())
    np.testing.assert_allclose(nis, nis_ref, rtol=1e-11)


def _compiled_joint_update(x, P, y, H, R, consider, threshold):
    mask = np.zeros(x.shape[1], dtype=bool)
    mask[list(consider)] = True
    return joint_update(*rows_arguments(x, P, y, H, R), mask, True, threshold)


JOINT = {"compiled": _compiled_joint_update, "batched": batched_joint_update}


@pytest.mark.benchmark_case
@pytest.mark.parametrize("runs", [1, 100])
@pytest.mark.parametrize("route", sorted(JOINT))
def test_bench_joint_update(benchmark, route: str, runs: int) -> None:
    """The numpy backend's joint update (the pre-filter's), n = 18, m = 3, sparse H, three
    consider states: the compiled loop over runs against the batched numpy route."""
    rng = np.random.default_rng(runs)
    n, m = 18, 3
    A = rng.standard_normal((runs, n, n))
    P = A @ np.swapaxes(A, 1, 2) / n + np.eye(n)
    H = rng.standard_normal((runs, m, n)) * (rng.random((runs, m, n)) < 0.25)
    R = np.repeat(0.1 * np.eye(m)[None], runs, axis=0)
    x, y = rng.standard_normal((runs, n)), rng.standard_normal((runs, m))
    benchmark.group = f"joint update n=18 m=3 K={runs}"
    result = benchmark(JOINT[route], x, P, y, H, R, (5, 6, 7), 1e9)
    reference = batched_joint_update(x, P, y, H, R, (5, 6, 7), 1e9)
    for got, want in zip(result, reference, strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())
