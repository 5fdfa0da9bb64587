"""The indirect schemes' per-block helpers: compiled routes equal their numpy references."""

from __future__ import annotations

import numpy as np
from nav_test_support import random_inputs, random_parameters, random_states

from fusion_arch.nav.navigation import propagate
from fusion_arch.schemes.indirect import _smoothed_gyro_rate


def test_smoothed_gyro_rate_compiled_equals_the_numpy_route() -> None:
    """Gyro dropouts on some steps (the ``modes`` runs), a run with no gyro reading at all in
    the block (keeps its previous rate before the low pass) and non-uniform steps."""
    runs, steps = 6, 12
    inputs = random_inputs(runs, steps, seed=5)
    gyro = inputs.gyro_available.copy()
    gyro[1] = False  # no gyro reading in this block
    inputs = inputs.unchecked_copy(gyro_available=gyro)
    trajectory = propagate(random_states(runs, 5), inputs, random_parameters(runs, 5))
    previous = np.linspace(-0.3, 0.4, runs)
    want = _smoothed_gyro_rate(trajectory, previous, compiled=False)
    got = _smoothed_gyro_rate(trajectory, previous)
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-15)
    assert np.isclose(got[1], previous[1], rtol=1e-15, atol=0.0)  # nothing new: it stays
    assert not np.any(np.isclose(np.delete(got, 1), np.delete(previous, 1)))  # these moved
