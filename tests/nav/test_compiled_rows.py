"""The compiled velocity and yaw-rate rows (fusion_arch/nav/compiled.py) equal their numpy
references — ``velocity_difference`` and ``angular_rate_difference`` with linearisation
"prediction", whose z and H are checked against finite differences in test_nav_error_model.py —
for every combination of encoder, gyro and accelerometer dropouts, at the navigation point and at
a separate linearisation point (the feed-forward filter's case)."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest
from nav_test_support import random_inputs, random_parameters, random_states

from fusion_arch.nav.arc import SERIES_LIMIT
from fusion_arch.nav.error_model import (
    ErrorMeasurement,
    angular_rate_difference,
    predicted_angular_rate_difference,
    predicted_rate_readings,
    predicted_velocity_difference,
    velocity_difference,
)
from fusion_arch.nav.preintegration import NavInputs

#: every (encoders, gyro, accelerometer) availability of a step, one run each, twice
COMBINATIONS = list(itertools.product([True, False], repeat=3)) * 2
RUNS = len(COMBINATIONS)


def _with_last_step_availability(block: NavInputs) -> NavInputs:
    """``block`` whose run r has the availability COMBINATIONS[r] on its last step."""
    masks = {
        name: getattr(block, name).copy()
        for name in ("encoder_available", "gyro_available", "accel_available")
    }
    for r, combination in enumerate(COMBINATIONS):
        for name, ok in zip(masks, combination, strict=True):
            masks[name][r, -1] = ok
    return replace(block, **masks)


def _assert_equal(got: ErrorMeasurement, want: ErrorMeasurement) -> None:
    np.testing.assert_array_equal(got.valid, want.valid)
    assert got.names == want.names
    np.testing.assert_array_equal(got.times, want.times)
    for a, b in ((got.difference, want.difference), (got.jacobian, want.jacobian)):
        assert a.shape == b.shape
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * max(np.max(np.abs(b)), 1.0))


@pytest.mark.parametrize("dt", [0.01, 1.0])
@pytest.mark.parametrize("separate_linearisation", [False, True])
@pytest.mark.parametrize("steps", [1, 7])
def test_compiled_velocity_rows_equal_the_numpy_route(
    steps: int, separate_linearisation: bool, dt: float
) -> None:
    """dt = 1 s: last-step turns large enough that sinc(Δθ/4) and its derivative leave their
    series branch."""
    block = _with_last_step_availability(random_inputs(RUNS, steps, seed=61 + steps, dt=dt))
    quarter_turns = np.abs(block.gyro_integral[:, -1]) / 4
    assert np.any(quarter_turns >= SERIES_LIMIT) == (dt > 0.1)
    state = random_states(RUNS, seed=62)
    parameters = random_parameters(RUNS, seed=63)
    at = (
        (random_states(RUNS, seed=64), random_parameters(RUNS, seed=65))
        if separate_linearisation
        else None
    )
    want = velocity_difference(state, parameters, block, at=at)
    got = predicted_velocity_difference(state, parameters, block, at=at)
    assert want.valid.any() and not want.valid.all()
    _assert_equal(got, want)


@pytest.mark.parametrize("modes", [False, True])
@pytest.mark.parametrize("steps", [1, 10, 40])
def test_compiled_rate_rows_equal_the_numpy_route(steps: int, modes: bool) -> None:
    block = random_inputs(RUNS, steps, seed=71 + steps, modes=modes)
    if modes:  # one run with no step where both the encoders and the gyro report
        gyro = block.gyro_available.copy()
        gyro[0] = ~block.encoder_available[0]
        block = replace(block, gyro_available=gyro)
    parameters = random_parameters(RUNS, seed=72)
    lin_parameters = random_parameters(RUNS, seed=73)
    rng = np.random.default_rng(74)
    speed = rng.uniform(0.0, 1.0, (RUNS, steps))
    rate = rng.uniform(-0.5, 0.5, RUNS)
    readings = predicted_rate_readings(block, lin_parameters, speed, rate)
    want = angular_rate_difference(parameters, block, at=(lin_parameters, readings))
    got = predicted_angular_rate_difference(parameters, block, lin_parameters, speed, rate)
    if modes:
        assert not want.valid.all()
    _assert_equal(got, want)
