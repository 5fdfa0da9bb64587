"""The compiled heading query of the indirect schemes (``ErrorStateContext.heading_at``, one
numba call) equals its numpy route through the increment chain, with gyro, encoder and held
heading steps in the block. (tests/models/test_models.py checks the query's Jacobian — now the
compiled one — as the linear response to perturbed errors.)"""

from __future__ import annotations

import numpy as np
import pytest
from nav_test_support import random_inputs, random_parameters, random_states

from fusion_arch.models.error_state import ERROR_STATE, ErrorStateContext
from fusion_arch.nav.navigation import propagate

RUNS = 6


@pytest.mark.parametrize(("steps", "modes"), [(1, False), (12, False), (40, True)])
def test_compiled_heading_query_equals_the_numpy_route(steps: int, modes: bool) -> None:
    block = random_inputs(RUNS, steps, seed=91 + steps, modes=modes)
    parameters = random_parameters(RUNS, seed=92)
    trajectory = propagate(random_states(RUNS, seed=93), block, parameters)
    if modes:
        assert {0, 1, 2} <= set(np.unique(trajectory.increments.heading_source))
    context = ErrorStateContext(
        block=block,
        trajectory=trajectory,
        parameters=parameters,
        error=np.zeros((RUNS, ERROR_STATE.size)),
        covariance=np.zeros((RUNS, ERROR_STATE.size, ERROR_STATE.size)),
        nominal_track_width_m=block.nominal_track_width_m,
    )
    rng = np.random.default_rng(94)
    times = np.sort(rng.uniform(block.start_time + 1e-6, block.end_time, 5))
    want_heading, want_jacobian = context.heading_at(times, compiled=False)
    got_heading, got_jacobian = context.heading_at(times)
    np.testing.assert_allclose(got_heading, want_heading, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got_jacobian, want_jacobian, rtol=0, atol=1e-12)
    assert np.abs(want_jacobian[:, :, 5:15]).max() > 0  # the parameter columns are exercised
