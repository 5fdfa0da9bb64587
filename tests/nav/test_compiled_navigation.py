"""The compiled navigation loop (fusion_arch/nav/compiled.py ``navigate``) equals the numpy
route of ``propagate`` — vectorised cumulative sums, checked against the exact arc motion and
``nav_step`` in test_navigation.py — in every heading, speed and INS fallback."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest
from nav_test_support import assert_every_fallback, random_inputs, random_parameters, random_states

from fusion_arch.nav.arc import SERIES_LIMIT
from fusion_arch.nav.navigation import StepIncrements, propagate

RUNS = 6


@pytest.mark.parametrize(
    ("steps", "modes", "dt"),
    [(1, False, 0.01), (10, False, 0.01), (25, True, 0.01), (400, True, 0.01), (40, True, 0.5)],
)
def test_compiled_navigation_equals_the_numpy_route(steps: int, modes: bool, dt: float) -> None:
    """dt = 0.5 s: turns large enough that sinc(Δθ/2) leaves its series branch."""
    inputs = random_inputs(RUNS, steps, seed=81 + steps, modes=modes, dt=dt)
    state = random_states(RUNS, seed=82)
    parameters = random_parameters(RUNS, seed=83)
    want = propagate(state, inputs, parameters, compiled=False)
    got = propagate(state, inputs, parameters)
    half_turns = np.abs(want.increments.heading_increment) / 2
    assert np.any(half_turns < SERIES_LIMIT)
    assert np.any(half_turns >= SERIES_LIMIT) == (dt > 0.1)
    if modes:
        assert_every_fallback(want.increments)
    for got_array, want_array in (
        (got.states, want.states),
        (got.speed, want.speed),
        *(
            (getattr(got.increments, f.name), getattr(want.increments, f.name))
            for f in fields(StepIncrements)
        ),
    ):
        assert got_array.shape == want_array.shape
        assert got_array.dtype == want_array.dtype
        scale = max(float(np.max(np.abs(want_array))), 1.0)
        np.testing.assert_allclose(got_array, want_array, rtol=0, atol=1e-12 * scale)
    np.testing.assert_array_equal(got.initial_state, want.initial_state)
