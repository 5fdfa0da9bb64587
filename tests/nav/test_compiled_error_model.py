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
from fusion_arch.schemes.indirect_feedforward import _propagated_pose_errors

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


@pytest.mark.parametrize(
    ("steps", "modes", "dt"),
    [(1, False, 0.01), (25, True, 0.01), (100, True, 0.01), (30, True, 0.5)],
)
def test_compiled_propagated_errors_equal_the_numpy_route(
    steps: int, modes: bool, dt: float
) -> None:
    """The feed-forward output's propagated pose errors δ_j = A_j δ_{j−1} + B_j δp: the compiled
    pass over the steps against the numpy route through the (K, J, 5, 15) step Jacobians, in
    every navigation fallback, with an error in every state and parameter."""
    inputs = random_inputs(RUNS, steps, seed=61 + steps, modes=modes, dt=dt)
    trajectory = propagate(random_states(RUNS, seed=62), inputs, random_parameters(RUNS, seed=63))
    if modes:
        assert_every_fallback(trajectory.increments)
    error = np.random.default_rng(64).normal(scale=0.05, size=(RUNS, 15))
    compiled = _propagated_pose_errors(trajectory, error, 0.4, compiled=True)
    reference = _propagated_pose_errors(trajectory, error, 0.4, compiled=False)
    assert compiled.shape == (RUNS, steps, 3)
    np.testing.assert_allclose(compiled, reference, rtol=0, atol=1e-12 * np.max(np.abs(reference)))
    drift_only = error.copy()
    drift_only[:, :5] = 0.0  # the parameter coupling alone moves the pose
    assert np.max(np.abs(_propagated_pose_errors(trajectory, drift_only, 0.4))) > 1e-6
