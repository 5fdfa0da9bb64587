"""The compiled joint statistics of the numpy backend's sequential update (S and the NIS by
elimination, fusion_arch/filters/compiled.py) equal the explicit-inverse route; the NIS the
sequential update takes from its own innovations equals both; the compiled joint update equals
the batched numpy one (tests/kalman_support.py)."""

from __future__ import annotations

import numpy as np
import pytest
from kalman_support import batched_joint_update

from fusion_arch.filters.compiled import (
    joint_statistics,
    joint_update,
    rows_arguments,
    sequential_rows,
    sequential_rows_nis,
)


def _spd(rng: np.random.Generator, runs: int, dim: int) -> np.ndarray:
    a = rng.standard_normal((runs, dim, dim))
    m = a @ np.swapaxes(a, 1, 2) / dim + np.eye(dim)
    return 0.5 * (m + np.swapaxes(m, 1, 2))


@pytest.mark.parametrize("m", [1, 2, 5])
def test_joint_statistics_equal_explicit_inverse(m: int) -> None:
    rng = np.random.default_rng(60 + m)
    runs, n = 6, 15
    P = _spd(rng, runs, n)
    H = rng.standard_normal((runs, m, n)) / np.sqrt(n)
    H[2, 0] = 0.0  # a row without data (variance 1 below)
    R = _spd(rng, runs, m) * 0.3
    R[2, 0, :] = R[2, :, 0] = 0.0
    R[2, 0, 0] = 1.0
    y = 3.0 * rng.standard_normal((runs, m))
    S, nis = joint_statistics(*rows_arguments(P, H, R, y))
    S_ref = H @ P @ np.swapaxes(H, 1, 2) + R
    nis_ref = np.einsum("km,kmn,kn->k", y, np.linalg.inv(S_ref), y)
    np.testing.assert_allclose(S, S_ref, rtol=0, atol=1e-13 * np.abs(S_ref).max())
    np.testing.assert_allclose(nis, nis_ref, rtol=1e-11, atol=0)
    assert np.all(nis > 0)


def test_joint_statistics_pivot_on_a_permuted_system() -> None:
    """A row order that needs pivoting (zero leading entry of S after elimination is avoided by
    the pivot): still the inverse's NIS."""
    P = np.zeros((1, 2, 2))
    H = np.eye(2)[None]
    R = np.array([[[0.0, 2.0], [2.0, 1.0]]])  # S = R: indefinite, S[0, 0] = 0
    y = np.array([[1.0, -0.5]])
    _, nis = joint_statistics(*rows_arguments(P, H, R, y))
    np.testing.assert_allclose(nis, y[0] @ np.linalg.inv(R[0]) @ y[0], rtol=1e-14)


@pytest.mark.parametrize("m", [1, 4, 7])
def test_sequential_innovations_give_the_joint_nis(m: int) -> None:
    """Σ y_k² / (hᵀPh + r)_k over the sequential rows is yᵀ S⁻¹ y (diagonal R): sparse rows, a
    zero row with data (skipped by the update, y²/r counted), a row without data (variance 1,
    y = 0); the posterior is :func:`sequential_rows`' to the last bit."""
    rng = np.random.default_rng(80 + m)
    runs, n = 5, 20
    P = _spd(rng, runs, n) * 1e-2
    H = rng.standard_normal((runs, m, n)) * (rng.random((runs, m, n)) < 0.3)
    r = rng.uniform(0.01, 0.5, (runs, m))
    y = rng.standard_normal((runs, m)) * 0.3
    H[1, 0] = 0.0  # zero row with an innovation
    H[3, -1], y[3, -1], r[3, -1] = 0.0, 0.0, 1.0  # a row without data
    x = rng.standard_normal((runs, n))
    args = rows_arguments(x, P, y, H, r)
    x_post, P_post, nis = sequential_rows_nis(*args)
    _, nis_joint = joint_statistics(*rows_arguments(P, H, r[..., None] * np.eye(m), y))
    S = H @ P @ np.swapaxes(H, 1, 2) + r[..., None] * np.eye(m)
    nis_inverse = np.einsum("km,kmn,kn->k", y, np.linalg.inv(S), y)
    np.testing.assert_allclose(nis, nis_joint, rtol=1e-11, atol=0)
    np.testing.assert_allclose(nis, nis_inverse, rtol=1e-11, atol=0)
    x_ref, P_ref = sequential_rows(*args)
    np.testing.assert_array_equal(x_post, x_ref)
    np.testing.assert_array_equal(P_post, P_ref)


@pytest.mark.parametrize("m", [1, 2, 4])
@pytest.mark.parametrize("gated", [False, True])
def test_joint_update_equals_the_batched_route(m: int, gated: bool) -> None:
    """Every output of the compiled joint update — x, P, S, NIS, accepted — equals the batched
    numpy route's to round-off: consider states (zero gain rows), a run the gate rejects (its
    prior kept), a run whose innovation is NaN (rejected where gated, NaN where not), a run whose
    P holds an inf (its NaN and inf entries where the products put them)."""
    rng = np.random.default_rng(200 + m)
    runs, n = 6, 18
    P = _spd(rng, runs, n) * 1e-2
    H = rng.standard_normal((runs, m, n)) * (rng.random((runs, m, n)) < 0.5)
    R = _spd(rng, runs, m) * 0.1
    y = rng.standard_normal((runs, m)) * 0.2
    y[2] *= 100.0  # far outside the gate
    y[4, 0] = np.nan
    P[5, 9, 9] = np.inf  # a diverged run: its P is not finite
    x = rng.standard_normal((runs, n))
    consider = (3, 7, 8)
    threshold = 20.0 if gated else None
    with np.errstate(invalid="ignore"):  # the inf's products: NaN, as intended
        reference = batched_joint_update(x, P, y, H, R, consider, threshold)
    mask = np.zeros(n, dtype=bool)
    mask[list(consider)] = True
    result = joint_update(*rows_arguments(x, P, y, H, R), mask, gated, threshold if gated else 0.0)
    names = ("x", "P", "S", "nis", "accepted")
    for name, got, want in zip(names, result, reference, strict=True):
        np.testing.assert_array_equal(np.isnan(got), np.isnan(want), err_msg=name)
        np.testing.assert_array_equal(np.isinf(got), np.isinf(want), err_msg=name)
        finite = np.isfinite(want)
        scale = np.abs(want[finite]).max() if finite.any() else 1.0
        np.testing.assert_allclose(got[finite], want[finite], rtol=0, atol=1e-13 * scale)
    accepted = result[4]
    assert accepted[2] != gated and accepted[4] != gated and accepted[[0, 1, 3]].all()
    assert not np.isfinite(result[1][5]).all()  # the diverged run stays non-finite
    finite_runs = [0, 1, 2, 3]  # a NaN innovation or P makes even a zero gain's step NaN
    np.testing.assert_array_equal(
        result[0][finite_runs][:, list(consider)], x[finite_runs][:, list(consider)]
    )
    if gated:
        np.testing.assert_array_equal(result[1][2], P[2])
