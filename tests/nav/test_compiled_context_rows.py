"""The indirect schemes' context queries and rows on their compiled routes equal the numpy
ones: the heading query (``ErrorStateContext.heading_at``, one numba call) equals its route
through the increment chain, with gyro, encoder and held heading steps in the block
(tests/models/test_models.py checks the query's Jacobian — now the compiled one — as the linear
response to perturbed errors); and ``YawRateDifference.measure`` wires the compiled rate rows to
the context as the numpy route would (linearisation-point parameters, the speed and rate the
context predicts); and the count phases appended to Φ and Q_d in one numba call
(``ErrorStateTransition.block``) equal the numpy assembly."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from nav_test_support import (
    NOISE,
    assert_rows_equal,
    random_inputs,
    random_parameters,
    random_states,
)

from fusion_arch.models.count_phase import with_count_phases
from fusion_arch.models.error_state import (
    ERROR_STATE,
    ErrorStateContext,
    ErrorStateTransition,
    VelocityDifference,
    YawRateDifference,
)
from fusion_arch.nav.error_model import angular_rate_difference, predicted_rate_readings
from fusion_arch.nav.navigation import propagate

RUNS = 6


def _context(
    steps: int, modes: bool, error_std: float = 0.0, standing: bool = False
) -> ErrorStateContext:
    """A propagated block; ``standing``: run 1's wheels read exactly zero."""
    block = random_inputs(RUNS, steps, seed=91 + steps, modes=modes)
    if standing:
        left, right = block.encoder_left.copy(), block.encoder_right.copy()
        left[1] = right[1] = 0.0
        block = replace(block, encoder_left=left, encoder_right=right)
    parameters = random_parameters(RUNS, seed=92)
    trajectory = propagate(random_states(RUNS, seed=93), block, parameters)
    if modes:
        assert {0, 1, 2} <= set(np.unique(trajectory.increments.heading_source))
    rng = np.random.default_rng(95)
    return ErrorStateContext(
        block=block,
        trajectory=trajectory,
        parameters=parameters,
        error=error_std * rng.standard_normal((RUNS, ERROR_STATE.size)),
        covariance=np.zeros((RUNS, ERROR_STATE.size, ERROR_STATE.size)),
        nominal_track_width_m=block.nominal_track_width_m,
        previous_rate=rng.uniform(-0.5, 0.5, RUNS),
    )


@pytest.mark.parametrize(("steps", "modes"), [(1, False), (12, False), (40, True)])
def test_compiled_heading_query_equals_the_numpy_route(steps: int, modes: bool) -> None:
    context = _context(steps, modes)
    block = context.block
    rng = np.random.default_rng(94)
    times = np.sort(rng.uniform(block.start_time + 1e-6, block.end_time, 5))
    want_heading, want_jacobian = context.heading_at(times, compiled=False)
    got_heading, got_jacobian = context.heading_at(times)
    np.testing.assert_allclose(got_heading, want_heading, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got_jacobian, want_jacobian, rtol=0, atol=1e-12)
    assert np.abs(want_jacobian[:, :, 5:15]).max() > 0  # the parameter columns are exercised


@pytest.mark.parametrize(("steps", "modes"), [(1, False), (12, False), (40, True)])
def test_rate_model_rows_equal_the_numpy_route_at_the_context(steps: int, modes: bool) -> None:
    context = _context(steps, modes, error_std=0.01)
    _, lin_parameters = context.linearisation_point()
    readings = predicted_rate_readings(
        context.block, lin_parameters, *context.predicted_speed_and_rate()
    )
    want = angular_rate_difference(context.parameters, context.block, at=(lin_parameters, readings))
    rows = YawRateDifference(0.003, 0.0, 0.01).measure(context)
    np.testing.assert_array_equal(rows.valid, want.valid)
    np.testing.assert_allclose(rows.jacobian[..., :15], want.jacobian, rtol=0, atol=1e-12)
    predicted = np.einsum("kmn,kn->km", rows.jacobian, context.error)
    np.testing.assert_allclose(
        rows.innovation, np.where(want.valid, want.difference - predicted, 0.0), atol=1e-12
    )
    assert np.abs(want.jacobian).max() > 0


@pytest.mark.parametrize(("steps", "modes"), [(1, False), (12, True)])
def test_compiled_count_phase_transition_equals_the_numpy_route(steps: int, modes: bool) -> None:
    """Φ and Q_d with the count phases appended: a standing left wheel (run 1), a standing
    robot (run 2), a wheel that turns back to where it was (run 3: zero net distance, no count)
    and moving wheels, with dropouts."""
    block = random_inputs(RUNS, steps, seed=97 + steps, modes=modes)
    left, right = block.encoder_left.copy(), block.encoder_right.copy()
    left[1] = 0.0
    left[2] = right[2] = 0.0
    if steps > 1:
        right[3] = 0.0
        right[3, :2] = [0.25 / block.dt[0], -0.25 / block.dt[1]]
        available = block.encoder_available.copy()
        available[3, :2] = True
        block = replace(block, encoder_available=available)
    block = replace(block, encoder_left=left, encoder_right=right)
    parameters = random_parameters(RUNS, seed=98)
    trajectory = propagate(random_states(RUNS, seed=99), block, parameters)
    transition = ErrorStateTransition(NOISE, tick_length_m=2e-4)
    want_phi, want_q = transition.block(trajectory, compiled=False)
    got_phi, got_q = transition.block(trajectory)
    np.testing.assert_allclose(got_phi, want_phi, rtol=0, atol=1e-15 * np.abs(want_phi).max())
    np.testing.assert_allclose(got_q, want_q, rtol=0, atol=1e-15 * np.abs(want_q).max())
    phases = slice(15, 19)
    counting = np.abs(want_q[:, 17, 17]) > 0, np.abs(want_q[:, 18, 18]) > 0
    assert not counting[0][1] and counting[1][1]  # the standing left wheel keeps its phase
    assert not counting[0][2] and not counting[1][2]
    assert counting[0][0] and counting[1][0]
    if steps > 1:
        assert not counting[1][3]
    assert np.abs(want_phi[:, :2, phases]).max() > 0


@pytest.mark.parametrize(
    ("steps", "modes", "standing"), [(1, False, False), (12, False, True), (40, True, False)]
)
def test_compiled_rate_model_equals_the_numpy_route(
    steps: int, modes: bool, standing: bool
) -> None:
    """The whole yaw-rate measurement in one numba call: z, H with the count-phase columns, the
    noise variance (ticks where the row does not span the block, the standstill figure where
    every wheel reads zero) and the innovation z − H δ̂⁻."""
    context = _context(steps, modes, error_std=0.01, standing=standing)
    model = YawRateDifference(0.003, 2e-4, 0.01)
    want = model.measure(context, compiled=False)
    assert_rows_equal(model.measure(context), want)
    assert np.all(want.jacobian[0, 0, 15:] != 0)  # run 0 spans its block: phase columns
    if modes:  # dropouts: rows that do not span the block, ticks as white noise
        assert np.any(np.all(want.jacobian[1:, 0, 15:] == 0, axis=1) & want.valid[1:, 0])
    if standing:
        assert want.variance[1, 0] < want.variance[0, 0]
    without_rate = replace(context, previous_rate=None)
    assert_rows_equal(model.measure(without_rate), model.measure(without_rate, compiled=False))


@pytest.mark.parametrize(
    ("steps", "modes", "standing"), [(1, False, False), (12, False, True), (40, True, False)]
)
def test_compiled_velocity_model_equals_the_numpy_route(
    steps: int, modes: bool, standing: bool
) -> None:
    """The whole velocity measurement in one numba call: along/across rows, their variances
    (the standstill figure where every wheel reads zero) and the innovation z − H δ̂⁻."""
    context = _context(steps, modes, error_std=0.01, standing=standing)
    model = VelocityDifference(0.02, 0.5, 0.01)
    want = model.measure(context, compiled=False)
    assert_rows_equal(model.measure(context), want)
    assert np.abs(want.jacobian[want.valid]).max() > 0
    if modes:
        assert not want.valid.all()
    if standing:
        assert want.variance[1, 0] < want.variance[0, 0]


def test_compiled_count_phases_of_a_direct_transition_equal_the_numpy_route() -> None:
    """``with_count_phases`` (the direct schemes: no coupling to the core), a shared Q and a
    standing wheel."""
    block = random_inputs(RUNS, 8, seed=120, modes=True)
    left = block.encoder_left.copy()
    left[2] = 0.0
    block = replace(block, encoder_left=left)
    rng = np.random.default_rng(121)
    core_f = np.eye(16) + 0.1 * rng.standard_normal((RUNS, 16, 16))
    core_q = np.diag(rng.uniform(0.1, 1.0, 16))
    want_f, want_q = with_count_phases(core_f, core_q, block, 3e-4, compiled=False)
    got_f, got_q = with_count_phases(core_f, core_q, block, 3e-4)
    np.testing.assert_array_equal(got_f, want_f)
    np.testing.assert_allclose(got_q, want_q, rtol=0, atol=1e-15 * np.abs(want_q).max())
    assert want_q[2, 18, 18] == 0.0 and want_q[2, 19, 19] > 0.0  # the standing left wheel


def _with_compass(context: ErrorStateContext, samples: int, seed: int) -> ErrorStateContext:
    """``context`` with compass samples inside its block: headings across ±π (the wrap), a
    missing reading (NaN) and a sample off the navigation grid (step −1)."""
    block = context.block
    rng = np.random.default_rng(seed)
    times = np.sort(rng.uniform(block.start_time + 1e-6, block.end_time, samples))
    step = np.searchsorted(block.time, times, side="left")
    step[-1] = -1
    heading = rng.uniform(-np.pi, np.pi, (RUNS, samples))
    heading[:, 0] = np.pi - 1e-3  # next to the wrap
    heading[2, 1] = np.nan
    block = block.unchecked_copy(compass_time=times, compass_heading=heading, compass_step=step)
    return replace(context, block=block)


@pytest.mark.parametrize(("steps", "modes"), [(1, False), (12, False), (40, True)])
def test_compiled_compass_rows_equal_the_generic_route(steps: int, modes: bool) -> None:
    """CompassHeading on the error-state context: the one-call route (``compass_rows``) equals
    the model's generic route through ``heading_at`` and ``parameter``."""
    from fusion_arch.models.compass import CompassHeading

    context = _with_compass(_context(steps, modes, error_std=0.01), samples=5, seed=steps)
    model = CompassHeading(3e-4)
    want = model.measure(context, compiled=False)
    got = model.measure(context)
    assert_rows_equal(got, want)
    assert want.valid.sum() == RUNS * 4 - 1  # the NaN and the off-grid sample are invalid
    assert np.abs(want.innovation).max() > 0.5  # real residuals, some across the wrap
    assert np.abs(want.jacobian[:, :, 5:14]).max() > 0  # the heading chain's parameter columns


def test_compiled_compass_rows_without_samples() -> None:
    from fusion_arch.models.compass import CompassHeading

    context = _context(12, False)
    rows = CompassHeading(3e-4).measure(context)
    assert rows.size == 0 and rows.innovation.shape == (RUNS, 0)
    assert rows.jacobian.shape == (RUNS, 0, ERROR_STATE.size)
