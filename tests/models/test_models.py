"""Models: measurement rows, state layouts, and every pose query's Jacobian against finite
differences (error state, total state, pre-filter), plus the pose-measurement registry."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from nav_test_support import (
    assert_jacobian,
    assert_rows_equal,
    central_difference,
    random_inputs,
    random_parameters,
    random_states,
)

from fusion_arch.models.base import POSE_MEASUREMENTS, MeasurementRows, StateLayout
from fusion_arch.models.error_state import ERROR_STATE, ErrorStateContext
from fusion_arch.models.total_state import (
    TOTAL_STATE,
    AccelerometerReadings,
    DirectContext,
    GyroReading,
    WheelSpeedReadings,
)
from fusion_arch.nav.direct_model import aggregate_interval, direct_state
from fusion_arch.nav.navigation import propagate
from fusion_arch.schemes.direct_prefilter import PREFILTER_STATE, PrefilterContext

RUNS = 4


def test_rows_zero_what_carries_no_data() -> None:
    valid = np.array([[True, False], [False, True]])
    rows = MeasurementRows.build(
        np.ones((2, 2)), np.ones((2, 2, 3)), 0.5, valid, ("a", "compass"), np.array([-1, 0])
    )
    assert np.all(rows.innovation[~valid] == 0) and np.all(rows.jacobian[~valid] == 0)
    r = rows.noise_covariance()
    assert r[0, 1, 1] == 1.0 and r[0, 0, 0] == 0.5 and r[0, 0, 1] == 0.0
    kept = rows.keep(np.array([[True], [False]]), rows.named("compass"))
    assert kept.valid.tolist() == [[True, False], [False, False]]
    assert kept.innovation[1, 1] == 0 and np.all(kept.jacobian[1, 1] == 0)
    both = MeasurementRows.stack([rows, MeasurementRows.empty(2, 3), kept])
    assert both.size == 4 and both.names == ("a", "compass", "a", "compass")


def test_layout_groups_name_their_columns() -> None:
    layout = StateLayout(("x", "y", "b"), {"pose": ("x", "y"), "parameters": ("b",)})
    assert layout.group("pose").tolist() == [0, 1] and layout.group("nothing").size == 0
    with pytest.raises(ValueError, match="unknown components"):
        StateLayout(("x",), {"pose": ("x", "q")})
    with pytest.raises(ValueError, match="distinct"):
        StateLayout(("x", "x"))


# --------------------------------------------------------------------------- error state
def _error_context(inputs, state, parameters) -> ErrorStateContext:
    trajectory = propagate(state, inputs, parameters, inputs.nominal_track_width_m)
    n = ERROR_STATE.size
    return ErrorStateContext(
        inputs,
        trajectory,
        parameters,
        np.zeros((inputs.runs, n)),
        np.eye(n)[None],
        inputs.nominal_track_width_m,
    )


@pytest.mark.parametrize("query", ["position_at", "heading_at"])
def test_error_state_pose_query_is_the_linear_response_to_errors_at_the_block_end(
    query: str,
) -> None:
    """Perturb the block's start state and parameters along 15 directions; the query's change at
    instants inside the block must be H·δ(t_f) with δ(t_f) the change of the final state."""
    inputs = random_inputs(RUNS, 40, seed=3, modes=False, dt=0.02)
    state, parameters = random_states(RUNS, seed=4), random_parameters(RUNS, seed=5)
    steps = np.array([5, 19, 39])
    times = inputs.time[steps]  # step ends: no arc inside a step to neglect
    base = _error_context(inputs, state, parameters)
    value, jacobian = getattr(base, query)(times)
    finals, changes = [], []
    eps = 1e-6
    for i in range(15):
        d = np.zeros(15)
        d[i] = eps
        moved = _error_context(inputs, state + d[:5], parameters + d[5:])
        delta_f = np.concatenate(
            [moved.final_state - base.final_state, np.broadcast_to(d[5:], (RUNS, 10))], axis=1
        )
        finals.append(delta_f)
        changes.append(getattr(moved, query)(times)[0] - value)
    x = np.stack(finals, axis=-1)  # (K, 15, 15): columns = responses δ(t_f)
    y = np.stack(changes, axis=-1)  # (K, C, [2,] 15)
    inverse = np.linalg.inv(x).reshape((RUNS,) + (1,) * (y.ndim - 3) + (15, 15))
    h_fd = y @ inverse
    np.testing.assert_allclose(jacobian[..., :15], h_fd, rtol=1e-4, atol=1e-9)
    assert np.all(jacobian[..., 15:] == 0)  # the count phases do not move the pose query


def test_error_state_position_inside_a_step_follows_the_arc() -> None:
    inputs = random_inputs(RUNS, 10, seed=6, modes=False)
    ctx = _error_context(inputs, random_states(RUNS, seed=7), random_parameters(RUNS, seed=8))
    ends, _ = ctx.position_at(inputs.time[[3, 4]])
    middle, _ = ctx.position_at(np.array([inputs.time[4] - 0.5 * inputs.dt[4]]))
    assert np.all(np.linalg.norm(middle[:, 0] - 0.5 * (ends[:, 0] + ends[:, 1]), axis=-1) < 1e-5)
    with pytest.raises(ValueError, match="inside the nav block"):
        ctx.position_at(np.array([inputs.time[-1] + 1.0]))


# --------------------------------------------------------------------------- total state
def _direct_context(x: np.ndarray, block) -> DirectContext:
    n = TOTAL_STATE.size
    return DirectContext(block, aggregate_interval(block), x, np.eye(n)[None], 0.32)


@pytest.mark.parametrize("query", ["position_at", "heading_at"])
def test_total_state_pose_query_equals_finite_differences(query: str) -> None:
    block = random_inputs(RUNS, 20, seed=9, modes=False)
    rng = np.random.default_rng(10)
    x = np.zeros((RUNS, TOTAL_STATE.size))
    x[:, :16] = direct_state(random_states(RUNS, seed=11)[:, :3], random_parameters(RUNS, seed=12))
    x[:, 3:6] = rng.uniform(-0.6, 0.6, (RUNS, 3))
    times = block.time[[2, 11, 19]] - 0.3 * block.dt[[2, 11, 19]]
    _, jacobian = getattr(_direct_context(x, block), query)(times)
    flat = lambda y: getattr(_direct_context(y, block), query)(times)[0].reshape(RUNS, -1)  # noqa: E731
    fd = central_difference(flat, x).reshape(jacobian.shape)
    assert_jacobian(jacobian, fd)
    assert jacobian.shape[:2] == (RUNS, 3) and jacobian.shape[-1] == TOTAL_STATE.size


@pytest.mark.parametrize("query", ["heading_at"])
def test_prefilter_pose_query_equals_finite_differences(query: str) -> None:
    block = random_inputs(RUNS, 20, seed=13, modes=False)
    rng = np.random.default_rng(14)
    x = rng.uniform(-1, 1, (RUNS, PREFILTER_STATE.size))
    times = block.time[[2, 11, 19]] - 0.3 * block.dt[[2, 11, 19]]

    def context(y: np.ndarray) -> PrefilterContext:
        n = PREFILTER_STATE.size
        return PrefilterContext(block, aggregate_interval(block), y, np.eye(n)[None], 0.3)

    _, jacobian = getattr(context(x), query)(times)
    flat = lambda y: getattr(context(y), query)(times)[0].reshape(RUNS, -1)  # noqa: E731
    fd = central_difference(flat, x).reshape(jacobian.shape)
    assert_jacobian(jacobian, fd)


def test_position_fix_model_is_registered_for_its_stream() -> None:
    assert "position_fix" in POSE_MEASUREMENTS
    block = random_inputs(RUNS, 5, seed=15, modes=False)
    assert block.stream_samples("position_fix")[0].size == 0
    assert replace(block).instants == {}


@pytest.mark.parametrize("linearised", [False, True])
@pytest.mark.parametrize(
    "model",
    [WheelSpeedReadings(0.02, 0.01), GyroReading(0.003), AccelerometerReadings(0.05)],
    ids=["wheels", "gyro", "accelerometer"],
)
def test_compiled_direct_rows_equal_the_numpy_route(model, linearised: bool) -> None:
    """Each direct-filter reading model in one numba call (the default) against its numpy
    route: dropouts (partial coverage, missing intervals), a standing robot (run 1), phases and
    calibration columns at the low-passed linearisation point."""
    block = random_inputs(RUNS, 12, seed=130, modes=True)
    left, right = block.encoder_left.copy(), block.encoder_right.copy()
    left[1] = right[1] = 0.0
    available = block.encoder_available.copy()
    available[2] = False  # no encoder reading in the interval
    available[1] = True
    gyro, accel = block.gyro_available.copy(), block.accel_available.copy()
    gyro[2] = accel[2] = False  # nor a gyro or accelerometer reading
    block = replace(
        block,
        encoder_left=left,
        encoder_right=right,
        encoder_available=available,
        gyro_available=gyro,
        accel_available=accel,
    )
    rng = np.random.default_rng(131)
    x = np.zeros((RUNS, TOTAL_STATE.size))
    x[:, :16] = direct_state(
        random_states(RUNS, seed=132)[:, :3], random_parameters(RUNS, seed=133)
    )
    x[:, 3:6] = rng.uniform(-0.6, 0.6, (RUNS, 3))
    x[:, 16:] = rng.uniform(-1e-4, 1e-4, (RUNS, 4))
    context = _direct_context(x, block)
    if linearised:
        context = replace(
            context,
            linearisation_rate=rng.uniform(-0.5, 0.5, RUNS),
            linearisation_speed=rng.uniform(0.0, 1.0, RUNS),
        )
    want = model.measure(context, compiled=False)
    assert_rows_equal(model.measure(context), want, tolerance=1e-14)
    assert want.valid.any() and not want.valid.all()
    if isinstance(model, WheelSpeedReadings):
        assert want.variance[1, 0] < want.variance[0, 0]  # standing: the standstill figure
        assert np.abs(want.jacobian[..., 16:]).max() > 0  # phase columns where covered


def test_compiled_direct_compass_rows_equal_the_generic_route() -> None:
    """CompassHeading on the direct filter's context: the one-call route (``compass_rows``)
    equals the model's generic route through ``heading_at`` and ``parameter``; readings across
    ±π, a missing reading and a sample off the navigation grid."""
    from fusion_arch.models.compass import CompassHeading

    block = random_inputs(RUNS, 20, seed=140, modes=False)
    rng = np.random.default_rng(141)
    times = np.sort(rng.uniform(block.start_time + 1e-6, block.end_time, 6))
    step = np.searchsorted(block.time, times, side="left")
    step[-1] = -1
    heading = rng.uniform(-np.pi, np.pi, (RUNS, times.size))
    heading[:, 0] = np.pi - 1e-3
    heading[1, 2] = np.nan
    block = block.unchecked_copy(compass_time=times, compass_heading=heading, compass_step=step)
    x = np.zeros((RUNS, TOTAL_STATE.size))
    x[:, :16] = direct_state(random_states(RUNS, seed=142)[:, :3], random_parameters(RUNS, 143))
    x[:, 3:6] = rng.uniform(-0.6, 0.6, (RUNS, 3))
    context = _direct_context(x, block)
    model = CompassHeading(2e-4)
    want = model.measure(context, compiled=False)
    assert_rows_equal(model.measure(context), want, tolerance=1e-14)
    assert want.valid.sum() == RUNS * 5 - 1
    assert np.abs(want.innovation).max() > 0.5
