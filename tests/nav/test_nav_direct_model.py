"""Direct (total-state) model: Jacobians vs finite differences, exact readings on analytic motion."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from nav_test_support import (
    TRACK_NOMINAL,
    Motion,
    assert_jacobian,
    central_difference,
    exact_log,
    random_parameters,
)

from fusion_arch.angles import wrap_angle
from fusion_arch.nav import parameters as P
from fusion_arch.nav.direct_model import (
    N_DIRECT_STATES,
    DirectProcessNoise,
    accelerometer_measurement,
    aggregate_interval,
    compass_measurement,
    direct_measurements,
    direct_state,
    encoder_measurement,
    gyro_measurement,
    measurement_variances,
    predict_velocities,
    propagate_pose,
)
from fusion_arch.nav.preintegration import filter_blocks, preintegrate

RUNS = 4


def _states(seed: int = 0, dt_turn: float = 1.0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    pose = np.column_stack([rng.uniform(-1, 1, (RUNS, 2)), rng.uniform(-2.5, 2.5, RUNS)])
    x = direct_state(pose, random_parameters(RUNS, seed=seed + 1))
    x[:, 3] = rng.uniform(0.1, 0.6, RUNS)
    x[:, 4] = dt_turn * rng.uniform(-1.5, 1.5, RUNS)
    x[:, 5] = rng.uniform(-0.5, 0.5, RUNS)
    return x


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize(
    "func",
    [
        lambda x: encoder_measurement(x, TRACK_NOMINAL),
        gyro_measurement,
        accelerometer_measurement,
        lambda x: compass_measurement(x, np.array([0.0, 0.013, 0.071])),
    ],
    ids=["encoders", "gyro", "accelerometer", "compass"],
)
def test_measurement_jacobians_equal_finite_differences(func, seed: int) -> None:
    x = _states(seed)
    _, analytic = func(x)
    assert_jacobian(analytic, central_difference(lambda y: func(y)[0], x))


@pytest.mark.parametrize("dt", [0.01, 0.1, 0.5])
def test_pose_propagation_jacobian_equals_finite_differences(dt: float) -> None:
    x = _states(3)
    _, analytic = propagate_pose(x, dt)
    numeric = central_difference(lambda y: propagate_pose(y, dt)[0], x)
    assert_jacobian(analytic, numeric)
    assert np.max(np.abs(analytic[:, :2, 4])) > 0.05 * dt**2  # ω bends the path: ~v·dt²/2


@pytest.mark.parametrize("dt", [0.01, 0.5, 2.0])
def test_compiled_pose_propagation_equals_the_numpy_route(dt: float) -> None:
    """One numba call (the default) against the numpy arc: the state, the wrapped heading
    and every entry of F, also with turns past the sinc series (ω Δt/2 up to ~1 rad)."""
    x = _states(4)
    x[0, 4] = 1.0  # a fast turn
    x[1, 2] = np.pi - 1e-3  # the heading wraps
    want_x, want_f = propagate_pose(x, dt, compiled=False)
    got_x, got_f = propagate_pose(x, dt)
    np.testing.assert_allclose(got_x, want_x, rtol=0, atol=1e-13)
    np.testing.assert_allclose(got_f, want_f, rtol=0, atol=1e-13)
    assert np.abs(want_x[:, 2]).max() <= np.pi


def test_velocity_prediction_jacobian_and_noise() -> None:
    x = _states(4)
    noise = DirectProcessNoise(
        jerk_density=0.5, angular_acceleration_density=0.2, parameter_random_walk=np.full(10, 1e-4)
    )
    predicted, f, q = predict_velocities(x, 0.1, noise)
    assert_jacobian(f, central_difference(lambda y: predict_velocities(y, 0.1, noise)[0], x))
    np.testing.assert_allclose(predicted[:, 3], x[:, 3] + 0.1 * x[:, 5])
    np.testing.assert_array_equal(np.delete(predicted, 3, axis=1), np.delete(x, 3, axis=1))
    assert q.shape == (N_DIRECT_STATES, N_DIRECT_STATES)
    np.testing.assert_allclose(
        q[3:6:2, 3:6:2], 0.25 * np.array([[1e-3 / 3, 1e-2 / 2], [1e-2 / 2, 0.1]])
    )
    assert np.all(np.linalg.eigvalsh(q) >= -1e-18)


@pytest.mark.parametrize("motion", [Motion(0.35, 0.6), Motion(0.0, -1.0), Motion(0.3, 0.0)])
def test_exact_readings_are_predicted_and_pose_reproduced(motion: Motion) -> None:
    """Truth-valued states predict the aggregated raw readings exactly; propagating the pose with
    the true interval velocities reproduces the motion (the filter loop without noise)."""
    params = random_parameters(RUNS, seed=9)
    inputs = preintegrate(exact_log(motion, params, duration=2.0))
    start = motion.nav_state(inputs.start_time)
    x = direct_state(start[:3], params, speed=motion.v0, yaw_rate=motion.omega)
    compass_rows = 0
    for s in filter_blocks(inputs, 5.0):
        block = inputs.block(s.start, s.stop)
        readings = aggregate_interval(block)
        rows = direct_measurements(x, readings, TRACK_NOMINAL)
        assert rows.valid.all()
        assert np.max(np.abs(rows.innovation())) < 1e-12
        compass_rows += int(rows.angular.sum())
        x, _ = propagate_pose(x, readings.duration)
        truth = motion.nav_state(block.end_time)
        assert np.max(np.abs(x[:, :2] - truth[:2])) < 1e-9
        assert np.max(np.abs(wrap_angle(x[:, 2] - truth[2]))) < 1e-12
    assert compass_rows >= 30


def test_measurement_rows_mask_unavailable_sensors() -> None:
    params = random_parameters(RUNS, seed=10)
    inputs = preintegrate(exact_log(Motion(0.3, 0.2), params, duration=1.0))
    block = inputs.block(3, 9)
    gyr = block.gyro_available.copy()
    gyr[1] = False
    rows = direct_measurements(
        direct_state(np.zeros(3), params),
        aggregate_interval(replace(block, gyro_available=gyr)),
        TRACK_NOMINAL,
    )
    g = rows.names.index("gyro")
    assert not rows.valid[1, g] and rows.valid[0, g]
    assert rows.jacobian[1, g].sum() == 0 and rows.innovation()[1, g] == 0
    var = measurement_variances(aggregate_interval(block), 0.01, 0.003, 0.02, 0.05)
    assert var.shape == rows.observed.shape
    np.testing.assert_allclose(var[:, g], 0.003**2 / aggregate_interval(block).duration)


def test_innovation_wraps_compass_rows() -> None:
    x = direct_state(np.array([0.0, 0.0, 3.1]), np.zeros((1, P.N_PARAMETERS)))
    params = random_parameters(1)
    inputs = preintegrate(exact_log(Motion(0.0, 0.0, pose0=(0, 0, 3.1)), params, duration=1.0))
    block = inputs.block(0, 10)
    readings = aggregate_interval(block)
    readings = replace(readings, compass_heading=np.full_like(readings.compass_heading, -3.1))
    rows = direct_measurements(x, readings, TRACK_NOMINAL)
    innov = rows.innovation()[0, rows.angular]
    np.testing.assert_allclose(innov, 2 * np.pi - 6.2, atol=1e-12)


def test_bad_state_shape_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match="direct state must have shape"):
        gyro_measurement(np.zeros((2, 15)))
    with pytest.raises(ValueError, match="min_coverage"):
        aggregate_interval(None, min_coverage=0.0)  # type: ignore[arg-type]
