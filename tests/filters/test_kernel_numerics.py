"""Numerical behaviour of the kernels: Joseph form robustness, χ² gating, input errors."""

from __future__ import annotations

import numpy as np
import pytest

from fusion_arch.filters import FilterpyBackend, KalmanBackend, NumpyBackend, make_backend

NUMPY = NumpyBackend()
FILTERPY = FilterpyBackend()
BACKENDS = [NUMPY, FILTERPY]


def _ill_conditioned_updates(seed: int, runs: int, n: int = 15, m: int = 3):
    """Priors with eigenvalues spread over 10 decades and almost exact measurements (R = 1e-9 I)."""
    rng = np.random.default_rng(seed)
    U, _ = np.linalg.qr(rng.standard_normal((runs, n, n)))
    eigenvalues = 10.0 ** rng.uniform(-4.0, 6.0, (runs, n))
    P = (U * eigenvalues[:, None, :]) @ np.swapaxes(U, 1, 2)
    P = 0.5 * (P + np.swapaxes(P, 1, 2))
    H = rng.standard_normal((runs, m, n))
    R = 1e-9 * np.eye(m)
    return np.zeros((runs, n)), P, np.zeros((runs, m)), H, R


def _cholesky_failures(matrices: np.ndarray) -> int:
    failures = 0
    for matrix in matrices:
        try:
            np.linalg.cholesky(matrix)
        except np.linalg.LinAlgError:
            failures += 1
    return failures


def test_joseph_form_keeps_covariance_positive_definite_where_standard_form_fails() -> None:
    x, P, z, H, R = _ill_conditioned_updates(seed=7, runs=1000)
    posterior = NUMPY.update(x, P, z, H, R).covariance
    np.testing.assert_array_equal(posterior, np.swapaxes(posterior, 1, 2))
    assert _cholesky_failures(posterior) == 0
    # the same 1000 updates with the standard form P − K H P (symmetrised to be fair)
    S = H @ P @ np.swapaxes(H, 1, 2) + R
    gain = P @ np.swapaxes(H, 1, 2) @ np.linalg.inv(S)
    standard = P - gain @ H @ P
    assert _cholesky_failures(0.5 * (standard + np.swapaxes(standard, 1, 2))) > 100
    # the two forms are the same update, apart from round-off relative to the prior
    difference = np.abs(posterior - standard).max(axis=(1, 2))
    assert np.all(difference <= 1e-9 * np.abs(P).max(axis=(1, 2)))


def _outlier_problem(m: int):
    """Run 0: a 10-σ innovation (NIS = 100); the others: 1 σ per whitened component (NIS = m)."""
    rng = np.random.default_rng(m)
    runs, n = 6, 15
    x = rng.standard_normal((runs, n))
    A = rng.standard_normal((runs, n, n))
    P = A @ np.swapaxes(A, 1, 2) / n + np.eye(n)
    H = rng.standard_normal((m, n)) / np.sqrt(n)
    R = np.diag(rng.uniform(0.1, 1.0, m))
    L = np.linalg.cholesky(H @ P @ H.T + R)
    whitened = np.ones((runs, m))
    whitened[0] = 0.0
    whitened[0, 0] = 10.0
    z = np.einsum("ij,kj->ki", H, x) + np.einsum("kij,kj->ki", L, whitened)
    return x, P, z, H, R


@pytest.mark.parametrize("backend", BACKENDS, ids=lambda b: b.name)
@pytest.mark.parametrize("method", ["update", "update_sequential"])
@pytest.mark.parametrize("m", [1, 2, 3])
def test_gate_rejects_ten_sigma_outlier_and_accepts_nominal(
    backend: KalmanBackend, method: str, m: int
) -> None:
    x, P, z, H, R = _outlier_problem(m)
    result = getattr(backend, method)(x, P, z, H, R, gate_probability=0.99)
    np.testing.assert_allclose(result.nis, [100.0] + [float(m)] * 5, rtol=1e-10)
    np.testing.assert_array_equal(result.accepted, [False] + [True] * 5)
    np.testing.assert_array_equal(result.mean[0], x[0])
    np.testing.assert_array_equal(result.covariance[0], P[0])
    assert np.all(
        np.trace(result.covariance[1:], axis1=1, axis2=2) < np.trace(P[1:], axis1=1, axis2=2)
    )
    ungated = getattr(backend, method)(x, P, z, H, R)
    assert ungated.accepted.all()
    np.testing.assert_array_equal(ungated.mean[1:], result.mean[1:])


def test_make_backend_names_and_unknown_name() -> None:
    assert make_backend("numpy").name == "numpy"
    assert make_backend("filterpy").name == "filterpy"
    with pytest.raises(
        ValueError, match=r"unknown filter backend 'torch'; allowed: 'filterpy', 'numpy'"
    ):
        make_backend("torch")


@pytest.mark.parametrize("backend", BACKENDS, ids=lambda b: b.name)
def test_sequential_rejects_correlated_noise(backend: KalmanBackend) -> None:
    x, P, z, H, _ = _outlier_problem(2)
    R = np.array([[1.0, 0.1], [0.1, 1.0]])
    with pytest.raises(ValueError, match="diagonal measurement_noise_covariance"):
        backend.update_sequential(x, P, z, H, R)
    backend.update(x, P, z, H, R)  # the joint update accepts it


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"covariance": np.eye(15)}, r"covariance must have shape \(6, 15, 15\)"),
        ({"measurement_matrix": np.ones((3, 15))}, r"measurement_matrix must have shape \(2, 15\)"),
        ({"measurement_noise_covariance": np.eye(3)}, "measurement_noise_covariance must have"),
        ({"predicted_measurement": np.zeros(2)}, r"predicted_measurement must have shape \(6, 2\)"),
        ({"active": np.ones(6)}, "active must be a boolean array of shape"),
        ({"active": np.ones(5, dtype=bool)}, "active must be a boolean array of shape"),
        ({"angle_components": (2,)}, r"angle_components must be distinct indices in \[0, 2\)"),
        ({"angle_components": (0, 0)}, "angle_components must be distinct"),
        ({"gate_probability": 1.0}, r"gate_probability must be in \(0, 1\)"),
        ({"measurement": np.zeros(6)}, r"measurement must have shape \(6, m\)"),
    ],
)
def test_update_input_errors(change: dict, message: str) -> None:
    x, P, z, H, R = _outlier_problem(2)
    arguments = {
        "mean": x,
        "covariance": P,
        "measurement": z,
        "measurement_matrix": H,
        "measurement_noise_covariance": R,
    }
    arguments.update(change)
    for backend in BACKENDS:
        for method in ("update", "update_sequential"):
            with pytest.raises(ValueError, match=message):
                getattr(backend, method)(**arguments)


def test_predict_input_errors() -> None:
    x, P = np.zeros((4, 3)), np.broadcast_to(np.eye(3), (4, 3, 3))
    with pytest.raises(
        ValueError, match=r"transition_matrix must have shape \(3, 3\) or \(4, 3, 3\)"
    ):
        NUMPY.predict(x, P, np.eye(4), np.eye(3))
    with pytest.raises(ValueError, match=r"propagated_mean must have shape \(4, 3\)"):
        NUMPY.predict(x, P, np.eye(3), np.eye(3), propagated_mean=np.zeros(3))
    with pytest.raises(ValueError, match=r"mean must have shape \(K, n\)"):
        NUMPY.predict(np.zeros(3), P, np.eye(3), np.eye(3))


def test_one_compiled_version_serves_shared_and_per_run_matrices() -> None:
    """Every call hands the compiled loop float64, C-contiguous, writable arrays (read-only
    broadcast views are copied), so shared H/R, per-run H/R and m = 1 reuse one compiled
    version (a second one would cost a compile of seconds inside a timed run)."""
    from fusion_arch.filters.compiled import sequential_rows

    backend = NumpyBackend()
    backend.prepare()
    rng = np.random.default_rng(7)
    n = 4
    for runs, m, shared in ((1, 1, True), (3, 2, True), (3, 2, False), (1, 3, False)):
        H = rng.standard_normal((m, n) if shared else (runs, m, n))
        R = np.eye(m) if shared else np.broadcast_to(np.eye(m), (runs, m, m))
        x = np.zeros((runs, n))
        P = np.broadcast_to(np.eye(n), (runs, n, n))  # read-only view, as callers may pass
        backend.update_sequential(x, P, rng.standard_normal((runs, m)), H, R)
    assert len(sequential_rows.signatures) == 1
