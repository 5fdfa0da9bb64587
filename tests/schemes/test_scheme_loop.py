"""Pieces of the one filtering loop (fusion_arch/schemes/base.py) on their compiled routes."""

from __future__ import annotations

import numpy as np

from fusion_arch.schemes.base import Belief, _finite_belief


def test_compiled_health_check_equals_the_numpy_expression() -> None:
    """A run is healthy when its mean is finite and its variances finite and ≥ −1e-12: NaN and
    infinite means and variances, a slightly and a clearly negative variance, and an off-diagonal
    NaN (not a variance: healthy)."""
    rng = np.random.default_rng(4)
    runs, n = 9, 6
    mean = rng.standard_normal((runs, n))
    covariance = np.repeat(np.eye(n)[None], runs, axis=0)
    mean[1, 2] = np.nan
    mean[2, 0] = np.inf
    covariance[3, 4, 4] = np.nan
    covariance[4, 1, 1] = -np.inf
    covariance[5, 3, 3] = -1e-13  # round-off: healthy
    covariance[6, 3, 3] = -1e-9
    covariance[7, 0, 1] = np.nan  # off the diagonal
    belief = Belief(mean=mean, covariance=covariance)
    want = _finite_belief(belief, compiled=False)
    np.testing.assert_array_equal(_finite_belief(belief), want)
    np.testing.assert_array_equal(want, [1, 0, 0, 0, 0, 1, 0, 1, 1])
