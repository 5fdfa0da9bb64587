"""The compass gate on measurement rows: the compiled acceptance equals its numpy route."""

from __future__ import annotations

import numpy as np
import pytest

from fusion_arch.filters.gating import CompassDecisions, gate_compass_rows
from fusion_arch.gating import CompassGate
from fusion_arch.models.base import MeasurementRows


def _problem(seed: int, runs: int = 6, n: int = 9, compass: int = 5):
    """Rows: two named others around ``compass`` compass rows, some invalid, one NaN innovation;
    a random SPD prior; a log of 40 compass samples, the block's at random indices."""
    rng = np.random.default_rng(seed)
    names = ("velocity_along", *("compass",) * compass, "angular_rate")
    m = len(names)
    valid = rng.uniform(size=(runs, m)) > 0.2
    innovation = rng.normal(0.0, 0.3, (runs, m))
    if compass:
        valid[0, 2] = True
        innovation[0, 2] = np.nan  # a broken reading: the χ² gate never accepts it
    jacobian = rng.normal(0.0, 1.0, (runs, m, n)) * (rng.uniform(size=(runs, m, n)) > 0.4)
    variance = rng.uniform(1e-4, 4e-3, (runs, m))
    rows = MeasurementRows.build(
        innovation,
        jacobian,
        variance,
        valid,
        names,
        sample=np.array([-1, *range(compass), -1]),
    )
    a = rng.normal(0.0, 0.03, (runs, n, n))
    covariance = a @ a.transpose(0, 2, 1) + 1e-4 * np.eye(n)
    log_samples = 40
    field_ok = rng.uniform(size=(runs, log_samples)) > 0.3
    sample_index = np.sort(rng.choice(log_samples, compass, replace=False))
    return rows, covariance, field_ok, sample_index


def _decisions(field_ok: np.ndarray) -> CompassDecisions:
    return CompassDecisions(
        time=np.arange(field_ok.shape[1], dtype=float),
        field_ok=field_ok,
        accepted=np.zeros_like(field_ok),
    )


@pytest.mark.parametrize("probability", [0.99, 0.5, None])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_compiled_gate_equals_the_numpy_route(probability, seed) -> None:
    """Same accepted rows, same zeroed rows, same recorded decisions — with the χ² gate at two
    probabilities (some rows rejected by it) and without it (field test and validity only)."""
    rows, covariance, field_ok, index = _problem(seed)
    gate = CompassGate(name="test", chi2_probability=probability)
    want_decisions, got_decisions = _decisions(field_ok), _decisions(field_ok)
    want = gate_compass_rows(rows, covariance, want_decisions, index, gate, compiled=False)
    got = gate_compass_rows(rows, covariance, got_decisions, index, gate)
    np.testing.assert_array_equal(got_decisions.accepted, want_decisions.accepted)
    np.testing.assert_array_equal(got.valid, want.valid)
    np.testing.assert_array_equal(got.innovation, want.innovation)
    np.testing.assert_array_equal(got.jacobian, want.jacobian)
    np.testing.assert_array_equal(got.variance, want.variance)
    assert got.names == want.names
    # the test can fail: rows were rejected, by the field test and (with a gate) by χ²
    compass = np.array([n == "compass" for n in rows.names])
    rejected = rows.valid[:, compass] & ~want.valid[:, compass]
    assert rejected.any()
    if probability is not None:
        field_passed = rows.valid[:, compass] & field_ok[:, index]
        assert (field_passed & ~want.valid[:, compass]).any()
        assert not want.valid[0, 2] and not want_decisions.accepted[0, index[1]]


def test_rows_without_compass_pass_unchanged() -> None:
    rows, covariance, field_ok, index = _problem(4, compass=0)
    gate = CompassGate(name="test", chi2_probability=0.99)
    assert gate_compass_rows(rows, covariance, _decisions(field_ok), index, gate) is rows


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_gate_meets_each_compass_row_as_a_sequential_update_reaches_it(seed) -> None:
    """The gated innovation and variance of a compass row are those a Kalman update with the
    interval's other valid rows leaves for it (filterpy's update as the reference): ν − h δx⁺
    and h P⁺ hᵀ + r, δx⁺ and P⁺ after the core rows from a zero error mean."""
    from filterpy.kalman import KalmanFilter

    from fusion_arch.filters.gating import core_conditioned_compass

    rows, covariance, _, _ = _problem(seed)
    columns = np.flatnonzero(np.array([n == "compass" for n in rows.names]))
    innovation, variance = core_conditioned_compass(rows, covariance, columns)
    n = covariance.shape[1]
    for k in range(covariance.shape[0]):
        core = [i for i in range(len(rows.names)) if i not in columns and rows.valid[k, i]]
        kf = KalmanFilter(dim_x=n, dim_z=max(len(core), 1))
        kf.x = np.zeros((n, 1))
        kf.P = covariance[k].copy()
        if core:
            kf.update(
                rows.innovation[k, core][:, None],
                R=np.diag(rows.variance[k, core]),
                H=rows.jacobian[k, core],
            )
        h = rows.jacobian[k, columns]
        want_innovation = rows.innovation[k, columns] - h @ kf.x[:, 0]
        want_variance = np.einsum("cn,nm,cm->c", h, kf.P, h) + rows.variance[k, columns]
        np.testing.assert_allclose(innovation[k], want_innovation, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(variance[k], want_variance, rtol=1e-9, atol=1e-15)


def test_a_direct_filter_gate_is_as_tight_as_its_gyro_makes_the_heading() -> None:
    """A heading whose rate is the gyro's measurement in the same update (the direct filter's ω
    state): against the prior the compass innovation's std grows with the time into the
    interval; given the gyro row it is the heading's own — the gate tightens by that much."""
    dt = 0.1
    # state (θ_start, ω); compass at 0.3 Δt, 0.6 Δt, 0.9 Δt into the interval: θ_start + ω·t
    prior = np.diag([np.radians(1.0) ** 2, 0.3**2])  # ω a random walk, not yet measured
    times = np.array([0.3, 0.6, 0.9]) * dt
    names = ("angular_rate", "compass", "compass", "compass")
    jacobian = np.array([[[0.0, 1.0], *[[1.0, t] for t in times]]])
    variance = np.array([[1e-6, *([np.radians(0.5) ** 2] * 3)]])
    rows = MeasurementRows.build(
        np.zeros((1, 4)),
        jacobian,
        variance,
        np.ones((1, 4), dtype=bool),
        names,
        sample=np.array([-1, 0, 1, 2]),
    )
    from fusion_arch.filters.gating import core_conditioned_compass

    columns = np.array([1, 2, 3])
    _, conditioned = core_conditioned_compass(rows, prior[None], columns)
    prior_variance = (
        np.einsum("cn,nm,cm->c", jacobian[0, 1:], prior, jacobian[0, 1:]) + variance[0, 1:]
    )
    assert np.all(np.diff(prior_variance) > 0)
    np.testing.assert_allclose(
        conditioned[0],
        prior[0, 0] + variance[0, 1:] + times**2 * 1e-6 * prior[1, 1] / (prior[1, 1] + 1e-6),
        rtol=1e-6,
    )


def test_a_core_row_that_sees_no_state_conditions_nothing_in_either_route() -> None:
    """A valid core row with H = 0 and r = 0 (a wheel that never moved, identified noise 0)
    would make S_c singular: both routes leave it out, so the gate meets the compass rows as if
    it were absent."""
    rows, covariance, field_ok, index = _problem(4)
    gate = CompassGate(name="test", chi2_probability=0.99)
    jacobian = rows.jacobian.copy()
    variance = rows.variance.copy()
    valid = rows.valid.copy()
    jacobian[:, 0] = 0.0
    variance[:, 0] = 0.0
    valid[:, 0] = True
    blind = MeasurementRows.build(
        rows.innovation, jacobian, variance, valid, rows.names, sample=rows.sample
    )
    absent_valid = valid.copy()
    absent_valid[:, 0] = False
    absent = MeasurementRows.build(
        rows.innovation, jacobian, variance, absent_valid, rows.names, sample=rows.sample
    )
    results = []
    for case, compiled in ((blind, True), (blind, False), (absent, False)):
        decisions = _decisions(field_ok)
        gate_compass_rows(case, covariance, decisions, index, gate, compiled=compiled)
        results.append(decisions.accepted)
    np.testing.assert_array_equal(results[0], results[2])
    np.testing.assert_array_equal(results[1], results[2])
