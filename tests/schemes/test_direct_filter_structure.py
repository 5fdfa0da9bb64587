"""direct_filter's pose advance propagates the covariance through the pose rows of F alone
(``transform_rows``); it must equal the dense F P Fᵀ."""

from __future__ import annotations

import numpy as np

from fusion_arch.nav.direct_model import propagate_pose
from fusion_arch.schemes.direct_filter import transform_rows


def test_row_transform_equals_the_dense_product() -> None:
    rng = np.random.default_rng(3)
    k, n = 4, 20
    state = rng.normal(size=(k, 16))
    _, f16 = propagate_pose(state, 0.1)
    f = np.broadcast_to(np.eye(n), (k, n, n)).copy()
    f[:, :16, :16] = f16
    np.testing.assert_array_equal(f[:, 3:, :], np.eye(n)[3:][None].repeat(k, 0))  # pose rows only
    a = rng.normal(size=(k, n, n))
    covariance = a @ np.swapaxes(a, 1, 2)
    want = f @ covariance @ np.swapaxes(f, 1, 2)
    got = transform_rows(covariance, f[:, :3, :], slice(0, 3))
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-12)


def test_compiled_interval_prediction_equals_the_numpy_route() -> None:
    """The velocity step with the count phases appended, in one numba call, against
    predict_velocities + with_count_phases: dropouts, a standing wheel (keeps its phase) and
    parameter random walks."""
    from dataclasses import replace

    from nav_test_support import random_inputs

    from fusion_arch.nav.direct_model import DirectProcessNoise
    from fusion_arch.schemes.direct_filter import predicted_interval

    rng = np.random.default_rng(5)
    k = 5
    block = random_inputs(k, 10, seed=6, modes=True)
    left = block.encoder_left.copy()
    left[2] = 0.0
    block = replace(block, encoder_left=left)
    mean = rng.normal(size=(k, 20))
    noise = DirectProcessNoise(0.3, 0.2, rng.uniform(0.0, 1e-3, 10))
    duration = float(np.sum(block.dt))
    want = predicted_interval(mean, duration, noise, block, 2e-4, compiled=False)
    got = predicted_interval(mean, duration, noise, block, 2e-4)
    for a, b, name in zip(got, want, ("x", "F", "Q"), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-15 * np.abs(b).max(), err_msg=name)
    assert want[2][2, 18, 18] == 0.0 < want[2][0, 18, 18]  # the standing left wheel keeps ε_e
    assert want[1][0, 3, 5] == duration
