"""The compiled block error model (fusion_arch/nav/compiled.py) equals its numpy reference,
``accumulate(step_jacobians(...))`` — itself checked against finite differences and the naive
full products in test_nav_error_model.py — in every navigation mode."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from nav_test_support import (
    NOISE,
    assert_every_fallback,
    random_inputs,
    random_parameters,
    random_states,
)

from fusion_arch.nav.arc import SERIES_LIMIT
from fusion_arch.nav.error_model import (
    accumulate,
    block_error_model,
    step_jacobians,
)
from fusion_arch.nav.navigation import propagate

RUNS = 6


@pytest.mark.parametrize("walks", [True, False])
@pytest.mark.parametrize(
    ("steps", "modes", "dt"),
    [(1, False, 0.01), (10, False, 0.01), (25, True, 0.01), (100, True, 0.01), (30, True, 0.5)],
)
def test_compiled_block_model_equals_the_numpy_route(
    steps: int, modes: bool, walks: bool, dt: float
) -> None:
    """Random blocks; with ``modes`` some steps lose the gyro, the encoders or the
    accelerometer (every heading, speed and INS fallback of the navigation); dt = 0.5 s turns
    far enough that sinc(Δθ/2) and its derivative leave their series branch."""
    noise = NOISE if walks else replace(NOISE, parameter_random_walk=np.zeros(10))
    inputs = random_inputs(RUNS, steps, seed=51 + steps, modes=modes, dt=dt)
    trajectory = propagate(random_states(RUNS, seed=52), inputs, random_parameters(RUNS, seed=53))
    half_turns = np.abs(trajectory.increments.heading_increment) / 2
    assert np.any(half_turns >= SERIES_LIMIT) == (dt > 0.1)
    if modes:
        assert_every_fallback(trajectory.increments)
    reference = accumulate(step_jacobians(trajectory), noise)
    compiled = block_error_model(trajectory, noise)
    for got, want in (
        (compiled.transition, reference.transition),
        (compiled.process_noise, reference.process_noise),
    ):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.max(np.abs(want)))
    np.testing.assert_array_equal(compiled.process_noise, compiled.process_noise.transpose(0, 2, 1))
