"""Pose NEES, its χ² band and NIS per dof."""

from __future__ import annotations

import numpy as np
import pytest
from metrics_support import estimate_of, log_with, straight_truth
from scipy.stats import chi2

from fusion_arch.angles import wrap_angle
from fusion_arch.metrics import compute_metrics, nees_band, nis_per_dof_mean, pose_nees
from fusion_arch.metrics.consistency import SINGULAR_CONDITION, _regular
from fusion_arch.truth_sampling import pose_at

RUNS, UPDATES = 200, 40


def _random_covariances(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """SPD 3×3 pose covariances: random rotations of std (1–30 cm, 1–30 cm, 0.2–5°)."""
    a = rng.normal(size=(*shape, 3, 3))
    q, _ = np.linalg.qr(a)
    std = rng.uniform([0.01, 0.01, 0.0035], [0.3, 0.3, 0.087], size=(*shape, 3))
    return np.einsum("...ij,...j,...kj->...ik", q, std**2, q)


def _gaussian_estimate(scale: float = 1.0, seed: int = 7):
    """Errors drawn from N(0, P) and the covariance reported as scale·P."""
    rng = np.random.default_rng(seed)
    truth = straight_truth()
    log = log_with(truth, runs=RUNS)
    update_t = np.linspace(0.5, truth.t[-1], UPDATES)
    cov = _random_covariances(rng, (RUNS, UPDATES))
    error = np.einsum("kuij,kuj->kui", np.linalg.cholesky(cov), rng.normal(size=(RUNS, UPDATES, 3)))
    pose = pose_at(truth, update_t)[None] + error
    pose[..., 2] = wrap_angle(pose[..., 2])
    return log, estimate_of(update_t, pose, update_t=update_t, pose_covariance=scale * cov), error


def test_nees_band_is_chi2_quantiles_over_runs():
    low, high = nees_band(runs=50, dof=3, confidence=0.95)
    assert low == pytest.approx(chi2.ppf(0.025, 150) / 50, rel=1e-12)
    assert high == pytest.approx(chi2.ppf(0.975, 150) / 50, rel=1e-12)
    assert nees_band(1) == pytest.approx((chi2.ppf(0.025, 3), chi2.ppf(0.975, 3)))
    with pytest.raises(ValueError, match="runs"):
        nees_band(0)


def test_nees_equals_the_quadratic_form():
    log, est, error = _gaussian_estimate()
    update_t, nees = pose_nees(log, est)
    np.testing.assert_array_equal(update_t, est.update_t)
    k, u = 3, 5
    expected = error[k, u] @ np.linalg.solve(est.pose_covariance[k, u], error[k, u])
    assert nees[k, u] == pytest.approx(expected, rel=1e-9)


def test_consistent_gaussian_estimate_averages_three_within_the_band():
    log, est, _ = _gaussian_estimate()
    _, nees = pose_nees(log, est)
    assert np.all(np.isfinite(nees))
    overall = float(nees.mean())
    low, high = nees_band(runs=RUNS * UPDATES)
    assert low <= overall <= high
    assert overall == pytest.approx(3.0, abs=0.15)
    per_update = nees.mean(axis=0)
    low, high = nees_band(runs=RUNS)
    inside = np.mean((per_update >= low) & (per_update <= high))
    assert inside >= 0.85  # 95 % expected
    row_means = compute_metrics(log, est).nees_pose_mean.to_numpy()
    np.testing.assert_allclose(row_means, nees.mean(axis=1), rtol=1e-12)


def test_overstated_covariance_falls_below_the_band():
    log, est, _ = _gaussian_estimate(scale=4.0)
    _, nees = pose_nees(log, est)
    low, _ = nees_band(runs=RUNS * UPDATES)
    assert nees.mean() < low
    assert nees.mean() == pytest.approx(0.75, abs=0.05)


def test_singular_and_non_finite_covariances_are_skipped():
    log, est, _ = _gaussian_estimate()
    cov = est.pose_covariance.copy()
    cov[0, 0] = np.diag([1e-2, 1e-2, 0.0])  # singular
    cov[0, 1] = np.diag([1e-2, 1e-2, 1e-16])  # condition number 1e14
    cov[0, 2] = np.nan
    est2 = estimate_of(est.t, est.pose, est.update_t, cov)
    _, nees = pose_nees(log, est2)
    assert np.all(np.isnan(nees[0, :3])) and np.all(np.isfinite(nees[0, 3:]))
    row = compute_metrics(log, est2).nees_pose_mean[0]
    assert row == pytest.approx(np.mean(nees[0, 3:]), rel=1e-12)


def test_update_times_must_lie_on_the_pose_grid():
    log, est, _ = _gaussian_estimate()
    shifted = estimate_of(est.t, est.pose, est.update_t + 0.01, est.pose_covariance)
    with pytest.raises(ValueError, match="update_t"):
        pose_nees(log, shifted)


def test_nis_mean_is_the_mean_of_nis_per_dof_over_used_updates():
    truth = straight_truth()
    t = np.array([1.0, 2.0, 3.0, 4.0])
    est = estimate_of(
        t,
        np.zeros((2, 4, 3)),
        update_t=t,
        nis=np.array([[3.0, np.nan, 8.0, 1.0], [np.nan, np.nan, np.nan, np.nan]]),
        nis_dof=np.array([[3.0, 0.0, 4.0, 0.0], [0.0, 0.0, 0.0, 0.0]]),
    )
    means = nis_per_dof_mean(est)
    assert means[0] == pytest.approx((1.0 + 2.0) / 2)
    assert np.isnan(means[1])
    np.testing.assert_allclose(compute_metrics(log_with(truth, runs=2), est).nis_mean, means)


def _eigenvalue_regularity(covariance: np.ndarray) -> np.ndarray:
    """The regularity test by eigenvalues alone (the second route)."""
    finite = np.all(np.isfinite(covariance), axis=(-2, -1))
    safe = np.where(finite[..., None, None], covariance, np.eye(3))
    eig = np.linalg.eigvalsh(0.5 * (safe + np.swapaxes(safe, -1, -2)))
    return finite & (eig[..., 0] > 0) & (eig[..., -1] <= SINGULAR_CONDITION * eig[..., 0])


def test_the_minors_shortcut_decides_regularity_as_the_eigenvalues_do():
    """200,000 symmetric 3×3 matrices, condition numbers 1 to 1e15 at scales 1e-8 to 1e4, 5 % of
    the eigenvalues negative, some zero, NaN or inf: the same answer, matrix by matrix, and both
    kinds of answer occur near the limit."""
    rng = np.random.default_rng(1)
    n = 200_000
    q, _ = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    log_condition = rng.uniform(0.0, 15.0, n)
    middle = 10.0 ** (rng.uniform(0.0, 1.0, n) * log_condition)
    eigenvalues = np.stack([np.ones(n), middle, 10.0**log_condition], axis=1)
    eigenvalues *= 10.0 ** rng.uniform(-8.0, 4.0, n)[:, None]
    eigenvalues *= np.where(rng.uniform(size=(n, 3)) < 0.05, -1.0, 1.0)
    cov = np.einsum("kij,kj,klj->kil", q, eigenvalues, q)
    cov[rng.uniform(size=n) < 0.01, 0, 1] = np.nan
    cov[rng.uniform(size=n) < 0.01, 2, 2] = np.inf
    cov[rng.uniform(size=n) < 0.02] = 0.0
    expected = _eigenvalue_regularity(cov)
    np.testing.assert_array_equal(_regular(cov), expected)
    near = (log_condition > 11.5) & (log_condition < 12.5)
    assert expected[near].any() and not expected[near].all()
