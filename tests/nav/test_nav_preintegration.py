"""Pre-integration: equal to brute-force overlap integrals on asynchronous jittered timetables with
latency, dropouts and outages; grid construction; compass mapping; blocks."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest
from nav_test_support import Motion, exact_log, random_inputs, random_parameters, timetable

from fusion_arch.log import SensorLog, Stream, sample_intervals
from fusion_arch.nav.direct_model import aggregate_interval, aggregate_intervals
from fusion_arch.nav.preintegration import filter_blocks, preintegrate

RUNS = 3
RATES = {"encoders": 50.0, "gyro": 137.0, "accelerometer": 93.0}
LATENCY = {"encoders": 0.0042, "gyro": 0.0017, "accelerometer": 0.0093}


def _random_log(gap: tuple[str, float, float] | None = None, dropouts: bool = True) -> SensorLog:
    rng = np.random.default_rng(5)
    streams = {}
    for i, (name, cols) in enumerate((("encoders", 2), ("gyro", 1), ("accelerometer", 2))):
        margin = 0.0 if name == "encoders" else 0.05
        t = timetable(RATES[name], 1.5 + 2 * margin, 0.2, seed=i, t0=1.0 - margin)
        if gap is not None and gap[0] == name:
            t = t[(t < gap[1]) | (t > gap[2])]
        values = rng.uniform(-1, 1, (RUNS, t.size, cols))
        if dropouts:
            lost = rng.uniform(size=(RUNS, t.size)) < 0.05
            lost[0] = False
            values[lost, 0] = np.nan
        attrs = {"rate_hz": RATES[name], "latency_s": LATENCY[name], "averaging": "interval"}
        streams[name] = Stream(t=t, values=values, attrs=attrs)
    return SensorLog(streams=streams, initial_pose=np.zeros(3), nominal_track_width_m=0.3)


def _brute_force(stream: Stream, name: str, a: np.ndarray, b: np.ndarray):
    """Σ_k value_k · |(a, b] ∩ (s_k, e_k]| by explicit loops; availability as documented."""
    end = stream.t - LATENCY[name]
    start = end - sample_intervals(stream.t, RATES[name])
    k_runs, _, cols = stream.values.shape
    integral = np.zeros((k_runs, a.size, cols))
    available = np.ones((k_runs, a.size), dtype=bool)
    for j in range(a.size):
        covered = 0.0
        for k in range(stream.t.size):
            overlap = min(b[j], end[k]) - max(a[j], start[k])
            if overlap <= 0:
                continue
            covered += overlap
            for r in range(k_runs):
                value = stream.values[r, k]
                if np.any(np.isnan(value)):
                    if overlap > 1e-9:
                        available[r, j] = False
                else:
                    integral[r, j] += value * overlap
        if covered < b[j] - a[j] - 1e-9:
            available[:, j] = False
    return np.where(available[..., None], integral, 0.0), available


@pytest.mark.parametrize("compiled", [True, False], ids=["merge_pass", "cumulative_sums"])
@pytest.mark.parametrize("gap", [None, ("gyro", 1.6, 1.75), ("accelerometer", 1.2, 1.3)])
def test_integrals_equal_brute_force(gap, compiled: bool) -> None:
    """Both routes (numba merge pass, numpy cumulative sums) equal brute force."""
    log = _random_log(gap)
    inputs = preintegrate(log, compiled=compiled)
    a, b = inputs.time_start, inputs.time
    for name, fields, mask in (
        ("gyro", ("gyro_integral",), "gyro_available"),
        ("accelerometer", ("accel_x_integral", "accel_y_integral"), "accel_available"),
    ):
        expect, ok = _brute_force(log.streams[name], name, a, b)
        np.testing.assert_array_equal(getattr(inputs, mask), ok)
        for i, field in enumerate(fields):
            np.testing.assert_allclose(getattr(inputs, field), expect[..., i], rtol=0, atol=1e-13)
        assert 0 < ok.sum() < ok.size  # dropouts (and the gap) remove some steps, not all
        assert ok[0].sum() > ok[1].sum() or gap is not None


def test_grid_is_the_latency_shifted_encoder_timetable() -> None:
    log = _random_log(dropouts=True)
    enc = log.streams["encoders"]
    inputs = preintegrate(log)
    assert inputs.grid_source == "encoders"
    np.testing.assert_array_equal(inputs.time, enc.t - LATENCY["encoders"])
    np.testing.assert_allclose(inputs.dt, sample_intervals(enc.t, RATES["encoders"]), atol=1e-15)
    ok = enc.valid
    np.testing.assert_array_equal(inputs.encoder_available, ok)
    np.testing.assert_array_equal(inputs.encoder_left[ok], enc.values[..., 0][ok])
    np.testing.assert_array_equal(inputs.encoder_right[ok], enc.values[..., 1][ok])
    assert np.all(inputs.encoder_left[~ok] == 0.0)


def test_encoder_outage_is_filled_with_unavailable_steps() -> None:
    log = _random_log(gap=("encoders", 1.5, 1.7), dropouts=False)
    inputs = preintegrate(log)
    np.testing.assert_allclose(inputs.time_start[1:], inputs.time[:-1], atol=1e-15)
    filler = ~inputs.encoder_available[0]
    assert 8 <= filler.sum() <= 11  # ~0.2 s at 50 Hz
    assert np.all(inputs.dt[filler] < 1.5 / RATES["encoders"])
    assert np.all(inputs.gyro_available[:, filler])  # the gyro still covers the hole


def test_log_without_encoders_uses_the_gyro_grid() -> None:
    log = _random_log(dropouts=False)
    log = SensorLog(
        streams={k: v for k, v in log.streams.items() if k != "encoders"},
        initial_pose=log.initial_pose,
        nominal_track_width_m=0.3,
    )
    inputs = preintegrate(log)
    gyro = log.streams["gyro"]
    assert inputs.grid_source == "gyro"
    assert not inputs.encoder_available.any()
    np.testing.assert_array_equal(inputs.time, gyro.t - LATENCY["gyro"])
    np.testing.assert_allclose(inputs.gyro_integral, gyro.values[..., 0] * inputs.dt, atol=1e-14)


def test_log_without_grid_stream_is_a_clear_error() -> None:
    log = _random_log(dropouts=False)
    log = SensorLog(
        streams={"accelerometer": log.streams["accelerometer"]},
        initial_pose=log.initial_pose,
        nominal_track_width_m=0.3,
    )
    with pytest.raises(ValueError, match="'encoders' or a 'gyro' stream"):
        preintegrate(log)


def test_compass_samples_map_to_their_nav_step_and_blocks() -> None:
    log = exact_log(Motion(0.3, 0.2), random_parameters(RUNS), duration=1.0)
    inputs = preintegrate(log)
    on = inputs.compass_step >= 0
    t, step = inputs.compass_time[on], inputs.compass_step[on]
    assert np.all(inputs.time_start[step] < t) and np.all(t <= inputs.time[step])
    assert np.all(inputs.compass_step[~on] == -1) and (~on).sum() >= 1  # margins outside
    blocks = filter_blocks(inputs, 7.0)
    assert blocks[0].start == 0 and blocks[-1].stop == inputs.steps
    assert all(a.stop == b.start for a, b in itertools.pairwise(blocks))
    spans = [inputs.time[s.stop - 1] - inputs.start_time for s in blocks]
    assert np.all(np.diff(np.ceil(np.array(spans) * 7.0 - 1e-9)) >= 1)
    counted = 0
    for s in blocks:
        block = inputs.block(s.start, s.stop)
        assert np.all((block.compass_step >= 0) & (block.compass_step < block.steps))
        assert np.all(block.time_start[block.compass_step] < block.compass_time)
        counted += block.compass_time.size
    assert counted == on.sum()


def test_block_bounds_are_checked() -> None:
    inputs = preintegrate(_random_log(dropouts=False))
    with pytest.raises(ValueError, match="non-empty range"):
        inputs.block(5, 5)
    with pytest.raises(ValueError, match="positive number of Hz"):
        filter_blocks(inputs, 0.0)


def test_aggregate_interval_means() -> None:
    inputs = preintegrate(_random_log(dropouts=True))
    block = inputs.block(10, 20)
    agg = aggregate_interval(block, min_coverage=0.5)
    ok = block.gyro_available
    expect = np.array(
        [block.gyro_integral[r, ok[r]].sum() / block.dt[ok[r]].sum() for r in range(RUNS)]
    )
    np.testing.assert_allclose(agg.gyro_rate, expect, rtol=1e-14)
    enc = block.encoder_available
    left = [
        np.sum(block.encoder_left[r] * block.dt * enc[r]) / block.dt[enc[r]].sum()
        for r in range(RUNS)
    ]
    np.testing.assert_allclose(agg.encoder_left, left, rtol=1e-14)
    np.testing.assert_allclose(agg.gyro_coverage, (ok * block.dt).sum(1) / block.dt.sum())
    assert agg.duration == pytest.approx(block.time[-1] - block.time_start[0], abs=1e-12)


@pytest.mark.parametrize("rate_hz", [1.0, 7.0, 50.0])
def test_all_intervals_at_once_equal_one_interval_at_a_time(rate_hz: float) -> None:
    """The direct schemes aggregate every filter interval in one pass (``aggregate_intervals``,
    sums by np.add.reduceat); each interval's readings must equal ``aggregate_interval`` of its
    block, dropouts and compass samples included."""
    inputs = preintegrate(_random_log(dropouts=True))
    blocks = filter_blocks(inputs, rate_hz)
    means = aggregate_intervals(inputs, blocks)
    for m, steps in enumerate(blocks):
        block = inputs.block(steps.start, steps.stop)
        got, want = means.readings(m, block), aggregate_interval(block)
        for name in want.__dataclass_fields__:
            np.testing.assert_allclose(
                getattr(got, name), getattr(want, name), rtol=1e-13, atol=1e-15, err_msg=name
            )
    for bad in (blocks[1:], [slice(0, 4), slice(4, 4), slice(4, inputs.steps)]):
        with pytest.raises(ValueError, match="consecutive non-empty blocks covering every"):
            aggregate_intervals(inputs, bad)


def test_nav_inputs_shapes_are_checked_and_default_compass_fits_k() -> None:
    inputs = random_inputs(RUNS, 6, modes=False)
    assert inputs.compass_heading.shape == (RUNS, 0)
    readings = aggregate_interval(inputs)
    assert readings.compass_heading.shape == (RUNS, 0)
    with pytest.raises(ValueError, match=r"NavInputs.gyro_available: expected shape \(K, J\)"):
        replace(inputs, gyro_available=inputs.gyro_available[:, :3])
    with pytest.raises(ValueError, match="dt must be positive"):
        replace(inputs, dt=-inputs.dt)


def test_compass_samples_of_a_block_equal_the_scan_of_every_sample() -> None:
    """``NavInputs.compass_samples`` (binary searches in the samples sorted by step) against
    the mask over every sample, with off-grid samples (step −1), several samples on one step and
    steps out of order; its cache does not leak into a block's copy."""
    rng = np.random.default_rng(17)
    steps = 50
    compass_step = rng.integers(-1, steps, 200)
    base = random_inputs(2, steps, seed=18, modes=False)
    inputs = replace(
        base,
        compass_time=np.sort(rng.uniform(base.start_time, base.end_time, 200)),
        compass_heading=rng.uniform(-3, 3, (2, 200)),
        compass_step=compass_step,
    )
    for start, stop in [(0, 1), (0, steps), (7, 19), (49, 50), (20, 21)]:
        want = np.flatnonzero((compass_step >= start) & (compass_step < stop))
        np.testing.assert_array_equal(inputs.compass_samples(start, stop), want)
        block = inputs.block(start, stop)
        np.testing.assert_array_equal(block.compass_step, compass_step[want] - start)
        np.testing.assert_array_equal(block.compass_samples(0, stop - start), np.arange(want.size))


@pytest.mark.parametrize("gap", [None, ("gyro", 1.6, 1.75), ("encoders", 1.5, 1.7)])
def test_merge_pass_equals_cumulative_sums(gap) -> None:
    """The compiled merge pass and the numpy route give the same inputs: integrals to
    round-off, every availability mask identical (gaps, dropouts, filler steps)."""
    log = _random_log(gap)
    if gap is None:  # the gyro's own timetable as the grid: steps end on its sample boundaries
        log = replace(log, streams={k: v for k, v in log.streams.items() if k != "encoders"})
    fast, reference = preintegrate(log, compiled=True), preintegrate(log, compiled=False)
    for name in ("gyro_available", "accel_available", "encoder_available"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(reference, name), err_msg=name)
    for name in ("gyro_integral", "accel_x_integral", "accel_y_integral"):
        np.testing.assert_allclose(
            getattr(fast, name), getattr(reference, name), rtol=1e-12, atol=1e-15, err_msg=name
        )
