"""Error-state model: Jacobians vs finite differences, first-order propagation, block accumulation,
measurement rows, zero differences on exact data, feedback conventions."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from nav_test_support import (
    NOISE,
    Motion,
    assert_jacobian,
    central_difference,
    exact_log,
    random_inputs,
    random_parameters,
    random_states,
)

from fusion_arch.angles import wrap_angle
from fusion_arch.nav import parameters as P
from fusion_arch.nav.arc import unit
from fusion_arch.nav.error_model import (
    N_ERROR_STATES,
    ErrorStateNoise,
    accumulate,
    angular_rate_difference,
    apply_correction,
    block_error_model,
    compass_difference,
    encoder_readings_from_ins,
    error_between,
    predicted_rate_readings,
    step_jacobians,
    velocity_difference,
)
from fusion_arch.nav.navigation import (
    HeadingSource,
    InsSource,
    SpeedSource,
    nav_step,
    propagate,
    step_increments,
)
from fusion_arch.nav.preintegration import NavInputs, filter_blocks, preintegrate

RUNS = 6


def _every_mode_inputs(steps: int = 1, seed: int = 0, dt: float = 0.01) -> NavInputs:
    """RUNS runs, each step in a different fallback combination (dt 0.3 s: large turns)."""
    inputs = random_inputs(RUNS, steps, seed=seed, modes=False, dt=dt)
    enc = np.ones((RUNS, steps), dtype=bool)
    gyr = enc.copy()
    acc = enc.copy()
    gyr[1] = False  # heading from encoders
    enc[2] = False  # speed from INS
    acc[3] = False  # INS slaved to encoders
    enc[4] = acc[4] = False  # INS held, speed from INS
    enc[5] = gyr[5] = False  # heading held
    return replace(inputs, encoder_available=enc, gyro_available=gyr, accel_available=acc)


def _state_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = a - b
    d[..., 2] = wrap_angle(d[..., 2])
    return d


def test_step_modes_cover_every_branch() -> None:
    inputs = _every_mode_inputs()
    traj = propagate(random_states(RUNS), inputs, random_parameters(RUNS))
    inc = traj.increments
    assert set(inc.heading_source[:, 0]) == set(HeadingSource)
    assert set(inc.speed_source[:, 0]) == set(SpeedSource)
    assert set(inc.ins_source[:, 0]) == set(InsSource)


@pytest.mark.parametrize("dt", [0.01, 0.3])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_step_transition_equals_finite_differences(seed: int, dt: float) -> None:
    inputs = _every_mode_inputs(seed=seed, dt=dt)
    params = random_parameters(RUNS, seed=seed + 10)
    state = random_states(RUNS, seed=seed + 20)
    jac = step_jacobians(propagate(state, inputs, params))
    a_fd = central_difference(lambda s: nav_step(s, inputs, params), state)
    b_fd = central_difference(lambda p: nav_step(state, inputs, p), params)
    assert_jacobian(jac.nav_transition[:, 0], a_fd)
    assert_jacobian(jac.parameter_coupling[:, 0], b_fd)
    # the turning is real: the heading column of A is far from the identity
    assert np.max(np.abs(jac.nav_transition[:, 0, :, 2] - np.eye(5)[2])) > 1e-3


@pytest.mark.parametrize("dt", [0.01, 0.3])
@pytest.mark.parametrize("seed", [0, 1])
def test_noise_input_equals_finite_differences_wrt_raw(seed: int, dt: float) -> None:
    inputs = _every_mode_inputs(seed=seed, dt=dt)
    params = random_parameters(RUNS, seed=seed + 3)
    state = random_states(RUNS, seed=seed + 4)
    jac = step_jacobians(propagate(state, inputs, params))
    fields = (
        "encoder_left",
        "encoder_right",
        "gyro_integral",
        "accel_x_integral",
        "accel_y_integral",
    )
    raw0 = np.stack([getattr(inputs, f)[:, 0] for f in fields], axis=1)

    def with_raw(raw: np.ndarray) -> np.ndarray:
        changed = replace(inputs, **{f: raw[:, i, None] for i, f in enumerate(fields)})
        return nav_step(state, changed, params)

    g_fd = central_difference(with_raw, raw0)
    assert_jacobian(jac.sensor_noise_input[:, 0], g_fd)


def test_small_turn_series_branch_matches_finite_differences() -> None:
    inputs = _every_mode_inputs(seed=5)
    inputs = replace(
        inputs,
        gyro_integral=inputs.gyro_integral * 1e-4,
        encoder_right=inputs.encoder_left + 1e-5,
    )
    params = random_parameters(RUNS, seed=6)
    state = random_states(RUNS, seed=7)
    jac = step_jacobians(propagate(state, inputs, params))
    assert_jacobian(
        jac.nav_transition[:, 0],
        central_difference(lambda s: nav_step(s, inputs, params), state),
    )
    assert_jacobian(
        jac.parameter_coupling[:, 0],
        central_difference(lambda p: nav_step(state, inputs, p), params),
    )


def _nonlinear_vs_linear(delta_scale: float, inputs, params, state, phi) -> np.ndarray:
    rng = np.random.default_rng(99)
    delta = delta_scale * rng.standard_normal((RUNS, N_ERROR_STATES))
    delta[:, 5:] *= random_parameters(1, seed=1)[0] * 10  # parameter-sized
    est = propagate(state, inputs, params).final_state
    true = propagate(state + delta[:, :5], inputs, params + delta[:, 5:]).final_state
    nonlinear = _state_diff(true, est)
    linear = np.einsum("kij,kj->ki", phi[:, :5], delta)
    return nonlinear - linear, linear


def test_error_propagation_over_100_steps_is_first_order() -> None:
    inputs = random_inputs(RUNS, 100, seed=31, modes=True)
    params = random_parameters(RUNS, seed=32)
    state = random_states(RUNS, seed=33)
    model = block_error_model(propagate(state, inputs, params), NOISE)
    phi = model.transition
    r1, lin1 = _nonlinear_vs_linear(1e-3, inputs, params, state, phi)
    r2, _ = _nonlinear_vs_linear(5e-4, inputs, params, state, phi)
    r4, _ = _nonlinear_vs_linear(2.5e-4, inputs, params, state, phi)
    n1, n2, n4 = (np.linalg.norm(r, axis=1) for r in (r1, r2, r4))
    assert np.all(n1 < 0.05 * np.linalg.norm(lin1, axis=1))
    np.testing.assert_allclose(n1 / n2, 4.0, rtol=0.1)
    np.testing.assert_allclose(n2 / n4, 4.0, rtol=0.05)


def _naive_accumulation(jac, noise: ErrorStateNoise) -> tuple[np.ndarray, np.ndarray]:
    phis = jac.transition_matrices()
    gs = jac.noise_input_matrices()
    var = noise.step_variances(jac.dt)
    k, steps = phis.shape[:2]
    phi = np.broadcast_to(np.eye(N_ERROR_STATES), (k, N_ERROR_STATES, N_ERROR_STATES)).copy()
    q = np.zeros_like(phi)
    for j in range(steps):
        suffix = np.broadcast_to(np.eye(N_ERROR_STATES), phi.shape).copy()
        for i in range(j + 1, steps):
            suffix = phis[:, i] @ suffix
        gq = gs[:, j] * var[j]
        q += suffix @ gq @ gs[:, j].transpose(0, 2, 1) @ suffix.transpose(0, 2, 1)
        phi = phis[:, j] @ phi
    return phi, q


@pytest.mark.parametrize("chunk", [4, 32])
@pytest.mark.parametrize("walks", [True, False])
def test_block_accumulation_equals_naive_full_products(chunk: int, walks: bool) -> None:
    noise = NOISE if walks else replace(NOISE, parameter_random_walk=np.zeros(10))
    inputs = random_inputs(RUNS, 25, seed=41, modes=True)
    params = random_parameters(RUNS, seed=42)
    traj = propagate(random_states(RUNS, seed=43), inputs, params)
    jac = step_jacobians(traj)
    fast = accumulate(jac, noise, chunk=chunk)
    phi, q = _naive_accumulation(jac, noise)
    np.testing.assert_allclose(fast.transition, phi, rtol=0, atol=1e-12 * np.max(np.abs(phi)))
    np.testing.assert_allclose(fast.process_noise, q, rtol=0, atol=1e-12 * np.max(np.abs(q)))
    assert np.all(np.linalg.eigvalsh(fast.process_noise) > -1e-15)
    # parameter walks couple into the nav errors
    assert (np.max(np.abs(q[:, :5, 5:])) > 0) == walks


def test_block_accumulation_of_one_step_is_that_step() -> None:
    inputs = random_inputs(RUNS, 1, seed=44)
    params = random_parameters(RUNS, seed=45)
    jac = step_jacobians(propagate(random_states(RUNS), inputs, params))
    fast = accumulate(jac, NOISE)
    np.testing.assert_allclose(fast.transition, jac.transition_matrices()[:, 0], atol=0)
    g = jac.noise_input_matrices()[:, 0]
    q = (g * NOISE.step_variances(jac.dt)[0]) @ g.transpose(0, 2, 1)
    np.testing.assert_allclose(fast.process_noise, q, rtol=1e-14, atol=1e-20)


# ---------------------------------------------------------------- measurement rows


def _block_with_compass(steps: int, seed: int, modes: bool) -> NavInputs:
    inputs = random_inputs(RUNS, steps, seed=seed, modes=modes)
    rng = np.random.default_rng(seed)
    ts = inputs.time_start
    c_time = np.sort(rng.uniform(ts[0] + 1e-4, inputs.time[-1], 4))
    c_step = np.searchsorted(inputs.time, c_time, side="left")
    heading = rng.uniform(-3, 3, (RUNS, 4))
    heading[2, 1] = np.nan
    return replace(inputs, compass_time=c_time, compass_heading=heading, compass_step=c_step)


def _measurement_fd(func, state, params):
    """H = −∂z/∂(state, params) by central differences."""
    h_s = central_difference(lambda s: func(s, params), state)
    h_p = central_difference(lambda p: func(state, p), params)
    return -np.concatenate([h_s, h_p], axis=-1)


def _valid_last_step_block(seed: int, dt: float) -> NavInputs:
    """Every-mode block whose last step has encoders and accelerometer in every run (the gyro
    and encoder-fallback headings are both present)."""
    block = _every_mode_inputs(steps=3, seed=seed, dt=dt)
    block = replace(
        block,
        encoder_available=block.encoder_available | True,
        accel_available=block.accel_available | True,
    )
    assert len(set(block.gyro_available[:, -1])) == 2
    return block


def _with_last_encoder_step(block: NavInputs, step: NavInputs) -> NavInputs:
    left, right = block.encoder_left.copy(), block.encoder_right.copy()
    left[:, -1], right[:, -1] = step.encoder_left[:, 0], step.encoder_right[:, 0]
    return replace(block, encoder_left=left, encoder_right=right)


@pytest.mark.parametrize("dt", [0.01, 0.3])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_velocity_difference_row_equals_finite_differences(seed: int, dt: float) -> None:
    """linearisation="measurement": H = −∂z/∂(s, p) at the measured readings."""
    block = _valid_last_step_block(seed, dt)
    params = random_parameters(RUNS, seed=seed + 1)
    state = random_states(RUNS, seed=seed + 2)
    m = velocity_difference(state, params, block, linearisation="measurement")
    assert m.valid.all()

    def z(s: np.ndarray, p: np.ndarray) -> np.ndarray:
        return velocity_difference(s, p, block, linearisation="measurement").difference

    assert_jacobian(m.jacobian, _measurement_fd(z, state, params))


@pytest.mark.parametrize("dt", [0.01, 0.3])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_predicted_linearisation_is_the_derivative_at_the_predicted_readings(
    seed: int, dt: float
) -> None:
    """linearisation="prediction": H = −∂z/∂(s, p) with the last step's wheel speeds replaced by
    the INS-predicted ones (finite differences at fixed readings); z stays the measured one; the
    predicted readings null the along-track difference and keep the turn."""
    block = _valid_last_step_block(seed, dt)
    params = random_parameters(RUNS, seed=seed + 1)
    state = random_states(RUNS, seed=seed + 2)
    m = velocity_difference(state, params, block, linearisation="prediction")
    last = block.step(block.steps - 1)
    predicted = _with_last_encoder_step(block, encoder_readings_from_ins(state, params, last))

    def z(s: np.ndarray, p: np.ndarray) -> np.ndarray:
        return velocity_difference(s, p, predicted, linearisation="measurement").difference

    assert_jacobian(m.jacobian, _measurement_fd(z, state, params))
    measured = velocity_difference(state, params, block, linearisation="measurement")
    np.testing.assert_array_equal(m.difference, measured.difference)
    assert np.max(np.abs(m.jacobian - measured.jacobian)) > 1e-3  # the choice matters
    turn = propagate(state, last, params).increments.heading_increment[:, 0]
    at_prediction = velocity_difference(state, params, predicted).difference
    along = np.sum(at_prediction * unit(state[:, 2] - 0.5 * turn), axis=-1)
    np.testing.assert_allclose(along, 0.0, atol=1e-12)
    predicted_last = predicted.step(block.steps - 1)
    predicted_turn = propagate(state, predicted_last, params).increments.heading_increment[:, 0]
    np.testing.assert_allclose(predicted_turn, turn, rtol=1e-12, atol=1e-15)


def test_predicted_jacobian_ignores_the_measured_wheel_speeds() -> None:
    block = _valid_last_step_block(4, 0.01)
    params = random_parameters(RUNS, seed=5)
    state = random_states(RUNS, seed=6)
    noisy = replace(
        block, encoder_left=block.encoder_left + 0.05, encoder_right=block.encoder_right - 0.02
    )
    gyro = block.gyro_available[:, -1]  # encoder fallback: the measured turn is the prediction
    a = velocity_difference(state, params, block, linearisation="prediction").jacobian[gyro]
    b = velocity_difference(state, params, noisy, linearisation="prediction").jacobian[gyro]
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-14)


def test_predicted_linearisation_removes_the_noise_gain_correlation() -> None:
    """White wheel-speed noise n on the last step enters z; with H at the measured speeds
    E[H_sL·z] = −σ²(1 + s_L)/4 (along track: the cause of the common-scale drift of the indirect
    filter), with H at the prediction it is 0. K = 20000 noisy copies of one run."""
    draws, sigma = 20000, 0.05
    one = random_inputs(1, 2, seed=7, modes=False)
    state = np.repeat(random_states(1, seed=9), draws, axis=0)
    params = np.repeat(random_parameters(1, seed=8), draws, axis=0)
    block = one.select_runs(np.zeros(draws, dtype=np.intp))
    clean = encoder_readings_from_ins(state, params, block.step(1))
    noise = sigma * np.random.default_rng(10).standard_normal((draws, 2))
    noisy = _with_last_encoder_step(
        block,
        replace(
            clean,
            encoder_left=clean.encoder_left + noise[:, :1],
            encoder_right=clean.encoder_right + noise[:, 1:],
        ),
    )
    mean, error = {}, {}
    for mode in ("measurement", "prediction"):
        m = velocity_difference(state, params, noisy, linearisation=mode)
        product = np.einsum("kc,kc->k", m.jacobian[:, :, 5 + P.S_LEFT], m.difference)
        mean[mode], error[mode] = product.mean(), product.std() / np.sqrt(draws)
    expected = -0.25 * sigma**2 * (1.0 + params[0, P.S_LEFT])
    assert abs(expected) > 10 * error["measurement"]
    assert abs(mean["measurement"] - expected) < 4 * error["measurement"]
    assert abs(mean["prediction"]) < 4 * error["prediction"]


def test_unknown_linearisation_is_a_clear_error() -> None:
    block = _valid_last_step_block(0, 0.01)
    with pytest.raises(ValueError, match="linearisation must be one of"):
        velocity_difference(random_states(RUNS), random_parameters(RUNS), block, linearisation="x")


def test_velocity_difference_invalid_without_encoder_or_accel() -> None:
    block = _every_mode_inputs(steps=2, seed=3)
    m = velocity_difference(random_states(RUNS), random_parameters(RUNS), block)
    expect = block.encoder_available[:, -1] & block.accel_available[:, -1]
    np.testing.assert_array_equal(m.valid[:, 0], expect)
    assert np.all(m.difference[~m.valid] == 0) and np.all(m.jacobian[~m.valid] == 0)


@pytest.mark.parametrize("modes", [False, True])
def test_angular_rate_row_equals_finite_differences(modes: bool) -> None:
    block = random_inputs(RUNS, 12, seed=5, modes=modes)
    params = random_parameters(RUNS, seed=6)
    state = random_states(RUNS, seed=7)
    m = angular_rate_difference(params, block, linearisation="measurement")
    fd = _measurement_fd(lambda s, p: angular_rate_difference(p, block).difference, state, params)
    assert_jacobian(m.jacobian, fd)
    assert np.all(m.jacobian[:, :, :5] == 0)
    np.testing.assert_allclose(m.jacobian[:, 0, 5 + P.B_GYRO], 1.0)


def _rate_prediction(block, params, rate: float = 0.3):
    """A prediction of the readings from a speed and yaw rate not taken from the block."""
    speed = np.full(block.encoder_left.shape, 0.4)
    return predicted_rate_readings(block, params, speed, np.full(block.runs, rate))


@pytest.mark.parametrize("modes", [False, True])
def test_predicted_rate_linearisation_is_the_derivative_at_the_predicted_readings(
    modes: bool,
) -> None:
    """linearisation="prediction": H = −∂z/∂p on the predicted readings, on which the encoder and
    gyro rates agree (z vanishes) and the mean speed is the predicted one; z is the measured one."""
    block = random_inputs(RUNS, 12, seed=5, modes=modes)
    params = random_parameters(RUNS, seed=6)
    state = random_states(RUNS, seed=7)
    predicted = _rate_prediction(block, params)
    m = angular_rate_difference(params, block, at=(params, predicted))
    fd = _measurement_fd(
        lambda s, p: angular_rate_difference(p, predicted, linearisation="measurement").difference,
        state,
        params,
    )
    assert_jacobian(m.jacobian, fd)
    measured = angular_rate_difference(params, block, linearisation="measurement")
    np.testing.assert_array_equal(m.difference, measured.difference)
    assert np.max(np.abs(m.jacobian - measured.jacobian)) > 1e-3  # the choice matters
    both = block.encoder_available & block.gyro_available
    np.testing.assert_allclose(
        angular_rate_difference(params, predicted, linearisation="measurement").difference[
            both.any(axis=1)
        ],
        0.0,
        atol=1e-12,
    )
    after = propagate(state, predicted, params).increments
    np.testing.assert_allclose(after.encoder_speed[block.encoder_available], 0.4, rtol=1e-12)
    if modes:
        assert not both.all()


def test_predicted_rate_jacobian_ignores_the_block_readings() -> None:
    """Changing the wheel and gyro readings leaves the prediction's H unchanged (z and the
    measurement mode's H do change): H holds none of the block's encoder or gyro noise."""
    block = random_inputs(RUNS, 8, seed=31, modes=True)
    params = random_parameters(RUNS, seed=32)
    rng = np.random.default_rng(33)
    kick = 0.03 * rng.standard_normal(block.encoder_left.shape)
    noisy = replace(
        block,
        encoder_left=block.encoder_left - kick / (1.0 + params[:, P.S_LEFT, None]),
        encoder_right=block.encoder_right + kick / (1.0 + params[:, P.S_RIGHT, None]),
        gyro_integral=block.gyro_integral + 1e-3 * rng.standard_normal(block.gyro_integral.shape),
    )
    clean, moved = (
        angular_rate_difference(params, b, at=(params, _rate_prediction(block, params)))
        for b in (block, noisy)
    )
    np.testing.assert_allclose(moved.jacobian, clean.jacobian, rtol=0, atol=1e-14)
    assert np.min(np.abs(moved.difference - clean.difference)[clean.valid]) > 1e-4
    measured = (
        angular_rate_difference(params, noisy, linearisation="measurement").jacobian
        - angular_rate_difference(params, block, linearisation="measurement").jacobian
    )
    assert np.max(np.abs(measured[clean.valid[:, 0]])) > 1e-3


def test_predicted_rate_linearisation_removes_the_noise_gain_correlation() -> None:
    """One-step blocks (100 Hz filter) with white raw wheel noise n (std σ) on readings where
    z_ω = 0: with H at the measured readings E[H_sD·z] = var(ω_enc noise)/(1 + s_D) with
    var = σ²((1 + s_L)² + (1 + s_R)²)/b² (the cause of the s_track drift of the feedback
    filter), with H at a prediction that holds none of the block's noise it is 0. K = 20000
    noisy copies of one run."""
    draws, sigma = 20000, 0.01
    one = random_inputs(1, 1, seed=34, modes=False)
    one = replace(one, gyro_integral=0.02 * one.dt[None, :])  # nearly straight, as in a corridor
    params = np.repeat(random_parameters(1, seed=35), draws, axis=0)
    block = one.select_runs(np.zeros(draws, dtype=np.intp))
    inc = step_increments(block, params)
    rate = (inc.gyro_increment / block.dt[None, :])[:, 0]
    clean = predicted_rate_readings(block, params, inc.encoder_speed, rate)
    noise = sigma * np.random.default_rng(36).standard_normal((draws, 2))
    noisy = replace(
        clean,
        encoder_left=clean.encoder_left + noise[:, :1],
        encoder_right=clean.encoder_right + noise[:, 1:],
    )
    mean, error = {}, {}
    for mode, at in (("measurement", None), ("prediction", (params, clean))):
        m = angular_rate_difference(params, noisy, linearisation=mode, at=at)
        product = m.jacobian[:, 0, 5 + P.S_TRACK] * m.difference[:, 0]
        mean[mode], error[mode] = product.mean(), product.std() / np.sqrt(draws)
    p = params[0]
    track = (1.0 + p[P.S_TRACK]) * block.nominal_track_width_m
    variance = sigma**2 * ((1.0 + p[P.S_LEFT]) ** 2 + (1.0 + p[P.S_RIGHT]) ** 2) / track**2
    expected = variance / (1.0 + p[P.S_TRACK])
    assert abs(expected) > 10 * error["measurement"]
    assert abs(mean["measurement"] - expected) < 4 * error["measurement"]
    assert abs(mean["prediction"]) < 4 * error["prediction"]
    assert abs(mean["prediction"]) < 0.05 * expected


def test_unknown_rate_linearisation_is_a_clear_error() -> None:
    block = random_inputs(RUNS, 3, seed=1, modes=False)
    with pytest.raises(ValueError, match="linearisation must be one of"):
        angular_rate_difference(random_parameters(RUNS), block, linearisation="x")


@pytest.mark.parametrize("modes", [False, True])
def test_compass_row_equals_finite_differences(modes: bool) -> None:
    block = _block_with_compass(15, seed=8, modes=modes)
    params = random_parameters(RUNS, seed=9)
    state = random_states(RUNS, seed=10)
    m = compass_difference(state, params, block)
    assert m.difference.shape == (RUNS, 4) and not m.valid[2, 1]
    fd = _measurement_fd(lambda s, p: compass_difference(s, p, block).difference, state, params)
    fd = np.where(m.valid[..., None], fd, 0.0)
    assert_jacobian(m.jacobian, fd)


def test_compass_row_has_the_gyro_integral_form() -> None:
    """With the gyro available: H = δθ(t_f) − G(t_c, t_f)·δs_g − (t_f − t_c)·δb_g − δb_c."""
    block = _block_with_compass(15, seed=12, modes=False)
    rate = 0.37  # constant raw gyro rate, so G(t_c, t_f) = rate·(t_f − t_c) exactly
    block = replace(block, gyro_integral=np.full((RUNS, 15), rate) * block.dt)
    m = compass_difference(random_states(RUNS), random_parameters(RUNS), block)
    span = block.time[-1] - block.compass_time
    h = m.jacobian[0]
    np.testing.assert_allclose(h[:, 2], 1.0)
    np.testing.assert_allclose(h[:, 5 + P.B_COMPASS], -1.0)
    np.testing.assert_allclose(h[:, 5 + P.S_GYRO], -rate * span, rtol=1e-12)
    np.testing.assert_allclose(h[:, 5 + P.B_GYRO], -span, rtol=1e-12)
    others = np.delete(h, [2, 5 + P.B_COMPASS, 5 + P.S_GYRO, 5 + P.B_GYRO], axis=1)
    assert np.all(others == 0)


def test_compass_outside_block_is_a_clear_error() -> None:
    block = _block_with_compass(10, seed=1, modes=False)
    bad = replace(block, compass_step=np.array([-1, 0, 1, 2]))
    with pytest.raises(ValueError, match="inside the nav block"):
        compass_difference(random_states(RUNS), random_parameters(RUNS), bad)


def test_differences_vanish_with_true_parameters_on_exact_readings() -> None:
    motion = Motion(v0=0.3, omega=0.45)
    params = random_parameters(3, seed=21)
    log = exact_log(motion, params, duration=2.0)
    inputs = preintegrate(log)
    state = np.broadcast_to(motion.nav_state(inputs.start_time), (3, 5)).copy()
    worst = {"v": 0.0, "w": 0.0, "c": 0.0}
    compass_rows = 0
    for blk in filter_blocks(inputs, 10.0):
        block = inputs.block(blk.start, blk.stop)
        traj = propagate(state, block, params)
        state = traj.final_state
        zv = velocity_difference(state, params, block)
        zw = angular_rate_difference(params, block)
        zc = compass_difference(state, params, block)
        assert zv.valid.all() and zw.valid.all() and zc.valid.all()
        worst["v"] = max(worst["v"], np.max(np.abs(zv.difference)))
        worst["w"] = max(worst["w"], np.max(np.abs(zw.difference)))
        if zc.difference.size:
            worst["c"] = max(worst["c"], np.max(np.abs(zc.difference)))
        compass_rows += zc.difference.shape[1]
    assert compass_rows >= 30
    assert worst["v"] < 1e-12 and worst["w"] < 1e-12 and worst["c"] < 1e-12


def test_velocity_difference_vanishes_under_acceleration() -> None:
    motion = Motion(v0=0.05, omega=0.0, accel=0.5)
    params = random_parameters(3, seed=22)
    inputs = preintegrate(exact_log(motion, params, duration=1.5))
    state = np.broadcast_to(motion.nav_state(inputs.start_time), (3, 5)).copy()
    traj = propagate(state, inputs, params)
    for j in range(5, inputs.steps, 7):
        z = velocity_difference(traj.states[:, j], params, inputs.block(0, j + 1)).difference
        assert np.max(np.abs(z)) < 1e-12


def test_wrong_parameters_show_in_the_differences() -> None:
    """The differences see parameter errors with the sign H·δ predicts (first order)."""
    motion = Motion(v0=0.3, omega=0.45)
    params = random_parameters(3, seed=23)
    inputs = preintegrate(exact_log(motion, params, duration=1.0))
    delta = np.zeros((3, N_ERROR_STATES))
    delta[:, 5 + P.B_GYRO] = 2e-4
    delta[:, 5 + P.S_RIGHT] = -3e-4
    estimate = params - delta[:, 5:]
    block = inputs.block(0, 20)
    zw = angular_rate_difference(estimate, block, linearisation="measurement")
    predicted = np.einsum("kmn,kn->km", zw.jacobian, delta)
    np.testing.assert_allclose(zw.difference, predicted, rtol=1e-3)
    assert np.min(np.abs(zw.difference)) > 1e-4


def test_correction_and_error_are_inverse() -> None:
    state = random_states(RUNS, seed=1)
    state[0, 2] = 3.1
    params = random_parameters(RUNS, seed=2)
    delta = 1e-2 * np.random.default_rng(3).standard_normal((RUNS, N_ERROR_STATES))
    delta[0, 2] = 0.1  # wraps through ±π
    corrected_state, corrected_params = apply_correction(state, params, delta)
    assert -np.pi < corrected_state[0, 2] < 0
    back = error_between(corrected_state, corrected_params, state, params)
    np.testing.assert_allclose(back, delta, atol=1e-15)
    with pytest.raises(ValueError, match="error state must have shape"):
        apply_correction(state, params, delta[:, :14])


def test_noise_model_validation() -> None:
    with pytest.raises(ValueError, match="parameter_random_walk"):
        ErrorStateNoise(parameter_random_walk=np.zeros(3))
    with pytest.raises(ValueError, match="non-negative"):
        ErrorStateNoise(encoder_speed_std=-1.0)
    var = NOISE.step_variances(np.array([0.01, 0.02]))
    np.testing.assert_allclose(var[:, 2], 0.003**2 * np.array([0.01, 0.02]))
    np.testing.assert_allclose(var[:, 5 + P.B_GYRO], 1e-8 * np.array([0.01, 0.02]))


def test_normal_mode_transition_has_the_documented_structure() -> None:
    """All sensors available: A_j = I + a_j e_θᵀ, a_j = (−Δp_y, Δp_x, 0, −ΔV_y, ΔV_x); B_j has no
    s_track or compass column and the encoder columns only move the position."""
    inputs = random_inputs(RUNS, 8, seed=51, modes=False)
    traj = propagate(random_states(RUNS, seed=52), inputs, random_parameters(RUNS, seed=53))
    jac = step_jacobians(traj)
    step = traj.states - traj.previous_states
    a = np.stack([-step[..., 1], step[..., 0], 0 * step[..., 0], -step[..., 4], step[..., 3]], -1)
    expect = np.eye(5) + a[..., :, None] * np.eye(5)[2][None, None, None, :]
    np.testing.assert_allclose(jac.nav_transition, expect, rtol=0, atol=1e-15)
    b = jac.parameter_coupling
    assert np.all(b[..., P.S_TRACK] == 0) and np.all(b[..., P.B_COMPASS] == 0)
    assert np.all(b[..., 2:, [P.S_LEFT, P.S_RIGHT]] == 0)
    np.testing.assert_allclose(
        b[..., 2, P.B_GYRO], np.broadcast_to(inputs.dt, (RUNS, 8)), rtol=1e-15
    )
    np.testing.assert_allclose(b[..., 2, P.S_GYRO], inputs.gyro_integral, rtol=1e-15)
