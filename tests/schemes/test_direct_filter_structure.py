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
