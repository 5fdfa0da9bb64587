"""Compiled (numba) loops of the numpy backend: the sequential update's joint innovation
statistics and its scalar-by-scalar rows, and the joint update (:func:`joint_update`).

Joint statistics (:func:`joint_statistics`): S = H P Hᵀ + R and NIS = yᵀ S⁻¹ y of every run, from
the prior, with S⁻¹ y by Gaussian elimination with partial pivoting (m ≤ a few rows) — what the
sequential update reports and gates on.

The maths is that of :mod:`fusion_arch.filters.base` (Simon 2006 §7.1, Joseph form after Bucy &
Joseph 1968): for each run and each scalar row h with variance r, linearised at the prior x⁻::

    y_k = [z − h(x⁻)]_k − h (x − x⁻)
    g   = P h / (hᵀ P h + r)
    x  ← x + g y_k
    A   = P − g (hᵀ P)
    P  ← sym(A − (A h) gᵀ + r g gᵀ)        sym(M) = (M + Mᵀ)/2

the numpy kernel's order of operations per element (numpy's einsum sums its terms in its own
order, so the two agree to ~1e-16 relative, not to the last bit). A row that is zero in H for this run,
has a non-zero variance and a finite innovation, on a finite x and P, has zero gain: its step
reduces to P ← sym(P), which is what is done. The skip is decided per run, on that run's prior:
a zero row of infinite variance therefore leaves a finite P finite (the full step would make it
NaN, inf·0); the models give rows without data variance 1. Rows are processed in order; runs
are independent, one after the other.

Every argument is passed float64, C-contiguous and writable (:func:`rows_arguments`), so one
compiled version serves every call; :func:`warm_up` loads (or compiles) it before any timed
work. The compiled code is cached on disk (``cache=True``: next to this module, else numba's
user-wide cache, or ``NUMBA_CACHE_DIR``); where no cache location is writable it is compiled in
every process instead.

Why compiled: at K = 1 the numpy loop costs a dozen small array calls per row; at K = 100 its
(K, n, n) temporaries per row dominate the update. Measured in the same run
(``tests/benchmarks/test_bench_kernels.py``, ratios only). The filterpy backend stays the
reference the numpy backend is tested equal to (1e-9, ``tests/filters``).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from fusion_arch.jit import compiled

__all__ = [
    "finite_beliefs",
    "gate_rows",
    "joint_statistics",
    "joint_update",
    "repeated_while_turning",
    "rows_arguments",
    "sequential_rows",
    "sequential_rows_nis",
    "warm_up",
]


@compiled
def _symmetrise_in_place(P: np.ndarray) -> None:
    n = P.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            mean = 0.5 * (P[i, j] + P[j, i])
            P[i, j] = mean
            P[j, i] = mean


@compiled
def _all_finite(a: np.ndarray) -> bool:
    for value in a.ravel():
        if not np.isfinite(value):
            return False
    return True


@compiled
def sequential_rows(
    x_prior: np.ndarray, P_prior: np.ndarray, y: np.ndarray, H: np.ndarray, r: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Posterior (x (K, n), P (K, n, n)) of the sequential update of every run.

    ``x_prior`` (K, n), ``P_prior`` (K, n, n), ``y`` (K, m) the joint innovation z − h(x⁻),
    ``H`` (K, m, n), ``r`` (K, m) the row variances (the diagonal of R).
    """
    x, P, _ = sequential_rows_nis(x_prior, P_prior, y, H, r)
    return x, P


@compiled
def sequential_rows_nis(
    x_prior: np.ndarray, P_prior: np.ndarray, y: np.ndarray, H: np.ndarray, r: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`sequential_rows` and the joint NIS yᵀ S⁻¹ y (K,) of the same rows, from the rows
    themselves: Σ_k y_k² / (hᵀ P h + r)_k over the sequential innovations y_k and their
    variances at each row's step. With R diagonal these are the innovations whitened by
    S = L D Lᵀ (y_k = (L⁻¹ y)_k, D_kk = (hᵀ P h + r)_k: the innovation decomposition,
    Anderson & Moore 1979 §5.3), so the sum equals :func:`joint_statistics`' NIS — to round-off,
    ``tests/filters/test_compiled_kernels.py`` — without forming S or solving with it. A zero
    row (skipped) adds y_k² / r_k."""
    runs, n = x_prior.shape
    m = y.shape[1]
    x_out = x_prior.copy()
    P_out = P_prior.copy()
    nis = np.zeros(runs)
    Ph = np.empty(n)
    hP = np.empty(n)
    gain = np.empty(n)
    Ah = np.empty(n)
    nonzero = np.empty(n, dtype=np.int64)
    for k in range(runs):
        x = x_out[k]
        P = P_out[k]
        finite = _all_finite(P) and _all_finite(x)
        symmetric = False
        # hᵀP equals P h to the last bit while P is exactly symmetric (as the predict and every
        # row's symmetrisation leave it): then it is not computed a second time
        exact = _exactly_symmetric(P)
        for row in range(m):
            h = H[k, row]
            # the row's non-zero entries: every sum over h below skips the zero ones, whose
            # terms are exact zeros on a finite prior (all entries otherwise, so that a
            # non-finite P or x propagates as in the dense sums)
            count = 0
            for j in range(n):
                if h[j] != 0.0 or not finite:
                    nonzero[count] = j
                    count += 1
            zero = count == 0
            if zero and r[k, row] != 0.0 and np.isfinite(y[k, row]) and finite:
                nis[k] += y[k, row] ** 2 / r[k, row]
                if not symmetric:
                    _symmetrise_in_place(P)
                    symmetric = True
                continue
            symmetric = True
            y_k = y[k, row]
            for e in range(count):
                j = nonzero[e]
                y_k -= h[j] * (x[j] - x_prior[k, j])
            s = r[k, row]
            for i in range(n):
                acc_ph = 0.0
                for e in range(count):
                    j = nonzero[e]
                    acc_ph += P[i, j] * h[j]
                Ph[i] = acc_ph
            if exact:
                hP[:] = Ph
            else:
                for i in range(n):
                    acc_hp = 0.0
                    for e in range(count):
                        j = nonzero[e]
                        acc_hp += h[j] * P[j, i]
                    hP[i] = acc_hp
            hPh = 0.0
            for e in range(count):
                j = nonzero[e]
                hPh += h[j] * Ph[j]
            denominator = hPh + s
            nis[k] += y_k * y_k / denominator
            for i in range(n):
                gain[i] = Ph[i] / denominator
                x[i] += gain[i] * y_k
            for i in range(n):
                for j in range(n):
                    P[i, j] -= gain[i] * hP[j]
            for i in range(n):
                acc = 0.0
                for e in range(count):
                    j = nonzero[e]
                    acc += P[i, j] * h[j]
                Ah[i] = acc
            for i in range(n):
                for j in range(n):
                    P[i, j] = P[i, j] - Ah[i] * gain[j] + s * gain[i] * gain[j]
            _symmetrise_in_place(P)
            exact = True
    return x_out, P_out, nis


@compiled
def _exactly_symmetric(P: np.ndarray) -> bool:
    n = P.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            if P[i, j] != P[j, i]:
                return False
    return True


@compiled
def _solve_in_place(A: np.ndarray, X: np.ndarray) -> None:
    """X ← A⁻¹ X for a small square A (m, m) and X (m, c), by Gaussian elimination with partial
    pivoting (A is left upper triangular); a nearly singular A gives huge or non-finite values,
    an exactly singular one (a zero pivot) raises ZeroDivisionError."""
    m, columns = X.shape
    for c in range(m):  # forward elimination
        pivot = c
        for r in range(c + 1, m):
            if abs(A[r, c]) > abs(A[pivot, c]):
                pivot = r
        if pivot != c:
            for j in range(m):
                A[c, j], A[pivot, j] = A[pivot, j], A[c, j]
            for j in range(columns):
                X[c, j], X[pivot, j] = X[pivot, j], X[c, j]
        for r in range(c + 1, m):
            factor = A[r, c] / A[c, c]
            for j in range(c, m):
                A[r, j] -= factor * A[c, j]
            for j in range(columns):
                X[r, j] -= factor * X[c, j]
    for c in range(m - 1, -1, -1):  # back substitution
        for e in range(c + 1, m):
            for j in range(columns):
                X[c, j] -= A[c, e] * X[e, j]
        for j in range(columns):
            X[c, j] /= A[c, c]


@compiled
def joint_statistics(
    P: np.ndarray, H: np.ndarray, R: np.ndarray, y: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(S (K, m, m), NIS (K,)): S = H P Hᵀ + R and yᵀ S⁻¹ y of every run, for ``P`` (K, n, n),
    ``H`` (K, m, n), ``R`` (K, m, m), ``y`` (K, m); S⁻¹ y by Gaussian elimination with partial
    pivoting (a singular S gives a non-finite NIS)."""
    runs, m, n = H.shape
    S = np.empty((runs, m, m))
    nis = np.empty(runs)
    HP = np.empty((m, n))
    A = np.empty((m, m))
    b = np.empty((m, 1))
    for k in range(runs):
        h = H[k]
        for r in range(m):
            for j in range(n):
                acc = 0.0
                for c in range(n):
                    acc += h[r, c] * P[k, c, j]
                HP[r, j] = acc
        for r in range(m):
            for c in range(m):
                acc = 0.0
                for j in range(n):
                    acc += HP[r, j] * h[c, j]
                S[k, r, c] = acc + R[k, r, c]
        A[:, :] = S[k]
        b[:, 0] = y[k]
        _solve_in_place(A, b)  # b ← S⁻¹ y
        total = 0.0
        for c in range(m - 1, -1, -1):
            total += y[k, c] * b[c, 0]
        nis[k] = total
    return S, nis


@compiled
def joint_update(
    x_prior: np.ndarray,
    P_prior: np.ndarray,
    y: np.ndarray,
    H: np.ndarray,
    R: np.ndarray,
    consider: np.ndarray,
    gated: bool,
    threshold: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(x (K, n), P (K, n, n), S (K, m, m), NIS (K,), accepted (K,)) of the joint update of
    every run: the numpy backend's joint kernel (Simon 2006 §5.1, Joseph form) run by run.

    ``y`` (K, m) the innovation z − h, ``H`` (K, m, n), ``R`` (K, m, m), ``consider`` (n,) bool
    the Schmidt consider states (their gain rows zero: Simon 2006 §7.5). S = H P Hᵀ + R;
    S⁻¹ [H P | y] by Gaussian elimination with partial pivoting, so Kᵀ = S⁻¹ H P and
    NIS = yᵀ S⁻¹ y; x ← x + K y, A = P − K (H P), P ← sym(A − (A Hᵀ) Kᵀ + K R Kᵀ). Where
    ``gated``, a run whose NIS is not ≤ ``threshold`` (a NaN NIS included) keeps its prior.
    The sums skip H's zero entries and K's zero rows on a finite P only, so that a non-finite P
    propagates as in the dense products (0 · NaN is NaN)."""
    runs, n = x_prior.shape
    m = y.shape[1]
    x_out = x_prior.copy()
    P_out = P_prior.copy()
    S_out = np.empty((runs, m, m))
    nis = np.empty(runs)
    accepted = np.ones(runs, dtype=np.bool_)
    HP = np.empty((m, n))
    A = np.empty((m, m))
    X = np.empty((m, n + 1))
    gain_t = np.empty((m, n))  # Kᵀ, row by row (every inner loop below runs along a row)
    AH = np.empty((n, m))
    post = np.empty((n, n))
    for k in range(runs):
        P, h = P_prior[k], H[k]
        dense = not _all_finite(P)  # no skipped terms: NaN and inf propagate as in the products
        for r in range(m):  # H P over H's non-zero entries
            HP[r, :] = 0.0
            for c in range(n):
                value = h[r, c]
                if value != 0.0 or dense:
                    for j in range(n):
                        HP[r, j] += value * P[c, j]
            X[r, :n] = HP[r]
            X[r, n] = y[k, r]
        for r in range(m):
            for c in range(m):
                acc = 0.0
                for j in range(n):
                    acc += HP[r, j] * h[c, j]
                S_out[k, r, c] = acc + R[k, r, c]
                A[r, c] = S_out[k, r, c]
        _solve_in_place(A, X)  # X ← S⁻¹ [H P | y]
        total = 0.0
        for c in range(m):
            total += y[k, c] * X[c, n]
        nis[k] = total
        if gated and not total <= threshold:
            accepted[k] = False
            continue
        for c in range(m):
            for i in range(n):
                gain_t[c, i] = 0.0 if consider[i] else X[c, i]
        for i in range(n):
            acc = 0.0
            for c in range(m):
                acc += gain_t[c, i] * y[k, c]
            x_out[k, i] = x_prior[k, i] + acc
        for i in range(n):  # A = P − K (H P)
            post[i, :] = P[i]
            for c in range(m):
                g = gain_t[c, i]
                if g != 0.0 or dense:
                    for j in range(n):
                        post[i, j] -= g * HP[c, j]
        for i in range(n):  # A Hᵀ
            for c in range(m):
                acc = 0.0
                for j in range(n):
                    acc += post[i, j] * h[c, j]
                AH[i, c] = acc
        for i in range(n):  # + (K R − A Hᵀ) Kᵀ
            for c in range(m):
                weight = -AH[i, c]
                for e in range(m):
                    weight += gain_t[e, i] * R[k, e, c]
                if weight != 0.0 or dense:
                    for j in range(n):
                        post[i, j] += weight * gain_t[c, j]
        for i in range(n):
            for j in range(i, n):
                value = 0.5 * (post[i, j] + post[j, i])
                P_out[k, i, j] = value
                P_out[k, j, i] = value
    return x_out, P_out, S_out, nis, accepted


@compiled
def _wrapped(angle: float) -> float:
    """The angle in (−π, π] as atan2(sin, cos) (``np.angle(np.exp(1j · angle))``)."""
    return math.atan2(math.sin(angle), math.cos(angle))


@compiled
def repeated_while_turning(
    heading: np.ndarray, field_heading: np.ndarray, tolerance: float
) -> np.ndarray:
    """(K, C) bool of ``fusion_arch.gating._repeated_while_turning`` (its numpy loop the
    reference): the compass ``heading`` (K, C) [rad] repeats its last value while the field
    heading (unwrapped over the samples, NaN gaps held) turned by more than ``tolerance``
    [rad] since that value appeared."""
    runs, samples = heading.shape
    stuck = np.zeros((runs, samples), dtype=np.bool_)
    for k in range(runs):
        value, field_at_value, field_now = np.nan, np.nan, np.nan
        for c in range(samples):
            if math.isfinite(field_now):
                step = _wrapped(field_heading[k, c] - _wrapped(field_now))
                field_now += step if math.isfinite(step) else 0.0
            else:
                field_now = field_heading[k, c]
            same = heading[k, c] == value
            if not same and math.isfinite(heading[k, c]):
                value, field_at_value = heading[k, c], field_now
            stuck[k, c] = same and abs(field_now - field_at_value) > tolerance
    return stuck


@compiled
def finite_beliefs(mean: np.ndarray, covariance: np.ndarray, tolerance: float) -> np.ndarray:
    """(K,) the run's mean is finite and its covariance's diagonal finite and ≥ −``tolerance``
    (``schemes.base._finite_belief``)."""
    runs, n = mean.shape
    healthy = np.ones(runs, dtype=np.bool_)
    for k in range(runs):
        for i in range(n):
            variance = covariance[k, i, i]
            if not (
                math.isfinite(mean[k, i]) and math.isfinite(variance) and variance >= -tolerance
            ):
                healthy[k] = False
                break
    return healthy


@compiled
def _core_conditioned(
    innovation: np.ndarray,
    jacobian: np.ndarray,
    variance: np.ndarray,
    valid: np.ndarray,
    columns: np.ndarray,
    covariance: np.ndarray,
    k: int,
) -> tuple[np.ndarray, np.ndarray]:
    """((c,) innovation, (c,) its variance) of run ``k``'s rows ``columns`` given its other
    valid rows that see a state (H ≠ 0) (``filters.gating.core_conditioned_compass``, the reference): with U = H_c P hᵀ
    per gated row and S_c = H_c P H_cᵀ + R_c, ν' = ν − Uᵀ S_c⁻¹ y_c and
    s' = h P hᵀ + r − Uᵀ S_c⁻¹ U."""
    rows, n = jacobian.shape[1], jacobian.shape[2]
    count = columns.shape[0]
    gated = np.zeros(rows, dtype=np.bool_)
    for i in range(count):
        gated[columns[i]] = True
    core = np.empty(rows, dtype=np.intp)
    m = 0
    for row in range(rows):
        if not gated[row] and valid[k, row]:
            sees = False
            for a in range(n):
                if jacobian[k, row, a] != 0.0:
                    sees = True
                    break
            if sees:  # a row with H = 0 conditions nothing (and could make S_c singular)
                core[m] = row
                m += 1
    ph = np.zeros((n, m + count))  # P H_cᵀ and P hᵀ of the gated rows
    nonzero = np.empty(n, dtype=np.intp)
    for j in range(m + count):
        row = core[j] if j < m else columns[j - m]
        used = 0
        for b in range(n):  # the rows are sparse: a wheel row sees a few states
            if jacobian[k, row, b] != 0.0:
                nonzero[used] = b
                used += 1
        for a in range(n):
            total = 0.0
            for e in range(used):
                b = nonzero[e]
                total += covariance[k, a, b] * jacobian[k, row, b]
            ph[a, j] = total
    # of H P Hᵀ over core and gated rows [[S_c − R_c, U], [Uᵀ, h P hᵀ]]: S_c, U and the diagonal
    nu = np.empty(count)
    s = np.empty(count)
    for i in range(count):
        row = columns[i]
        total = 0.0
        for a in range(n):
            ha = jacobian[k, row, a]
            if ha != 0.0:
                total += ha * ph[a, m + i]
        nu[i] = innovation[k, row]
        s[i] = total + variance[k, row]
    if m == 0:
        return nu, s
    sc = np.empty((m, m))
    rhs = np.empty((m, count + 1))
    for i in range(m):
        row = core[i]
        for j in range(m + count):
            total = 0.0
            for a in range(n):
                ha = jacobian[k, row, a]
                if ha != 0.0:
                    total += ha * ph[a, j]
            if j < m:
                sc[i, j] = total
            else:
                rhs[i, j - m] = total
        sc[i, i] += variance[k, row]
        rhs[i, count] = innovation[k, row]
    u = rhs[:, :count].copy()
    _solve_in_place(sc, rhs)  # S_c⁻¹ [U, y_c]
    for j in range(count):
        shift = 0.0
        reduction = 0.0
        for i in range(m):
            shift += u[i, j] * rhs[i, count]
            reduction += u[i, j] * rhs[i, j]
        nu[j] -= shift
        s[j] -= reduction
    return nu, s


@compiled
def gate_rows(
    innovation: np.ndarray,
    jacobian: np.ndarray,
    variance: np.ndarray,
    valid: np.ndarray,
    columns: np.ndarray,
    covariance: np.ndarray,
    field_ok: np.ndarray,
    threshold: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(accept (K, c), innovation, jacobian, valid) of ``filters.gating.gate_compass_rows`` (its
    numpy route the reference): the rows ``columns`` (c,) of the (K, m) rows are accepted where
    valid, ``field_ok`` (K, c) and — for ``threshold`` ≥ 0 — ν'² ≤ threshold · s', the row's
    innovation and variance given the interval's other valid rows (:func:`_core_conditioned`,
    P ``covariance`` (K, n, n) the prior); the returned copies have every rejected row zeroed
    and invalid."""
    runs = innovation.shape[0]
    count = columns.shape[0]
    y = innovation.copy()
    h = jacobian.copy()
    ok = valid.copy()
    accept = np.zeros((runs, count), dtype=np.bool_)
    for k in range(runs):
        if threshold >= 0.0:
            nu, s = _core_conditioned(innovation, jacobian, variance, valid, columns, covariance, k)
        for i in range(count):
            row = columns[i]
            passed = valid[k, row] and field_ok[k, i]
            if passed and threshold >= 0.0:
                passed = nu[i] ** 2 <= threshold * s[i]
            accept[k, i] = passed
            if not passed:
                y[k, row] = 0.0
                h[k, row, :] = 0.0
                ok[k, row] = False
    return accept, y, h, ok


def rows_arguments(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """The arrays as float64, C-contiguous and writable (copies only where needed): the one
    layout :func:`sequential_rows` is compiled for."""
    return tuple(_float64_writable(a) for a in arrays)


def _float64_writable(array: np.ndarray) -> np.ndarray:
    """``np.require(array, np.float64, "CW")`` in three attribute checks (np.require costs a
    dozen Python calls, and this runs on every array of every update)."""
    if (
        type(array) is np.ndarray
        and array.dtype == np.float64
        and array.flags.c_contiguous
        and array.flags.writeable
    ):
        return array
    return np.array(array, dtype=np.float64, order="C")


@functools.cache
def warm_up() -> None:
    """Load (or compile) the kernels once per process, outside any timed region."""
    one = np.ones((1, 1, 1))
    repeated_while_turning(np.zeros((1, 1)), np.zeros((1, 1)), 0.1)
    finite_beliefs(np.zeros((1, 1)), one, 1e-12)
    gate_rows(
        np.zeros((1, 1)),
        one,
        np.ones((1, 1)),
        np.ones((1, 1), dtype=np.bool_),
        np.zeros(1, dtype=np.intp),
        one,
        np.ones((1, 1), dtype=np.bool_),
        1.0,
    )
    joint_statistics(*rows_arguments(one, one, one, np.zeros((1, 1))))
    joint_update(
        *rows_arguments(np.zeros((1, 1)), one, np.zeros((1, 1)), one, one),
        np.zeros(1, dtype=np.bool_),
        False,
        1.0,
    )
    sequential_rows(
        *rows_arguments(
            np.zeros((1, 1)),
            np.eye(1)[None],
            np.zeros((1, 1)),
            np.ones((1, 1, 1)),
            np.ones((1, 1)),
        )
    )
