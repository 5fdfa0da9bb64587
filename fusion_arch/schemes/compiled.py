"""The one filtering loop as one compiled (numba) call per log, for the schemes that have one.

:func:`indirect_feedback_loop` (``indirect_feedback``, ``invariant_ekf`` with ``invariant``,
``indirect_feedforward`` with ``feedforward``), :func:`direct_filter_loop` (``direct_filter``)
and :func:`direct_prefilter_loop` (``direct_prefilter``: its two filters' predict, the wheel
and compass rows, the gate, the joint Schmidt update of :func:`~fusion_arch.filters.compiled.
joint_update` and the covariance-weighted fusion with its position step) run every filter interval of
:meth:`fusion_arch.schemes.base.FilteringScheme._estimate` — the Gauss–Markov decay,
``navigate``, ``predict``, the measurement models, the compass gate, the sequential update, the
parameter projection, the correction and the records — by calling the compiled kernels the
Python loop calls one by one (:mod:`fusion_arch.nav.compiled`: ``navigate``,
``error_state_transition``, ``velocity_model_rows``, ``rate_model_rows``,
``compass_model_rows``, ``smoothed_gyro_rate``, ``direct_prediction``, ``wheel_speed_rows``,
``gyro_rows``, ``accelerometer_rows``, ``direct_compass_rows``, ``pose_advance``,
``se2_retract``, ``propagated_errors``; :mod:`fusion_arch.filters.compiled`: ``gate_rows``, ``sequential_rows`` with
the NIS of ``joint_statistics`` taken from its own innovations (``sequential_rows_nis``),
``finite_beliefs``). Only the glue between them is written again here: the
block slicing, the numpy backend's predict P ← sym(Φ P Φᵀ + Q) (x ← Φ x for the error state;
the direct model's own x⁻), the stacking of the rows, the projection onto
``filter.parameter_bounds``, the correction (feedback p ← p + δp̂, navigation ← navigation + δ̂
or exp(ζ̂) X̂, δ̂ ← 0 but for the count phases; or the direct filter's pose advance with
F P Fᵀ through its pose rows and the low-passed linearisation rate and speed) and the records.
The maths is that of those modules; the Python loop stays the reference, and both give the same
Estimate to round-off (``tests/schemes/test_compiled_loop.py``: every record, with and without
compass, dropouts, Gauss–Markov parameters, bound hits, decimation, K > 1).

Why: at K = 1 each kernel call from Python costs 10–20 µs of argument checks and boxing, and
the loop's glue ≈ 470 Python calls per update (``fusion_arch/bench.py``'s profile command),
several times the arithmetic of a 19-state update; one call per log leaves the arithmetic
(K = 1 ``waypoint_tour`` at 10 Hz: 0.07–0.09× the Python loop's time, README Performance).
Chosen by ``filter.compiled_loop`` (default true) through
:meth:`~fusion_arch.schemes.base.FilteringScheme.compiled_loop`; a scheme or configuration the
loop does not reproduce (another backend, the joint update, pose measurements, a subclass that
overrides a hook the loop writes again) runs the Python loop.

Compiling a loop takes ≈ 30 s once per machine (:func:`warm_up`, called by the scheme's
``prepare``); the machine code is cached on disk (:func:`fusion_arch.jit.compiled`). Numba keys
that cache on this module's own source: after editing a kernel the loops call (in
``nav/compiled.py`` or ``filters/compiled.py``), delete this folder's ``__pycache__/*.nbi`` /
``*.nbc`` files too, or the loops keep the old kernel.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from fusion_arch.filters.compiled import (
    finite_beliefs,
    gate_rows,
    joint_update,
    sequential_rows_nis,
)
from fusion_arch.filters.consistency import chi2_gate_threshold
from fusion_arch.jit import compiled, contiguous
from fusion_arch.nav.compiled import (
    _sinc,
    _sinc_derivative,
    accelerometer_rows,
    compass_model_rows,
    count_phase_transition,
    direct_compass_rows,
    direct_prediction,
    error_state_transition,
    gyro_rows,
    navigate,
    pose_advance,
    propagated_errors,
    rate_model_rows,
    se2_retract,
    smoothed_gyro_rate,
    velocity_model_rows,
    wheel_speed_rows,
)

__all__ = [
    "SharedArguments",
    "belief_arguments",
    "compass_arguments",
    "direct_filter_loop",
    "direct_prefilter_loop",
    "indirect_feedback_loop",
    "interval_mean_arguments",
    "limit_arguments",
    "log_arguments",
    "output_arguments",
    "record_arguments",
    "warm_up",
]

#: navigation errors δp, δθ, δv (the first five error states) and the ten parameter errors
_N_NAV, _N_CORE = 5, 15
#: the indirect rows before the compass rows: velocity along, across, yaw rate
_INDIRECT_CORE_ROWS = 3
#: the direct rows before the compass rows: wheels left, right, gyro, accelerometer x, y
_DIRECT_CORE_ROWS = 5
#: the direct state without its count phases (pose, v, ω, a, ten parameters)
_DIRECT_CORE = 16
_POSE_COLUMNS = 5  # the columns (x, y, θ, v, ω) of the pose advance's non-identity rows


@compiled
def _wrap(angle: float) -> float:
    """``angles.wrap_angle`` of one angle: (−π, π]."""
    wrapped = (angle + math.pi) % (2.0 * math.pi) - math.pi
    return math.pi if wrapped == -math.pi else wrapped


@compiled
def _append_rows(y, h, r, ok, first, y_from, h_from, r_from, ok_from) -> int:
    """One model's (K, m) rows into the stacked rows from row ``first``; returns first + m."""
    runs, m = y_from.shape
    for k in range(runs):
        for i in range(m):
            row = first + i
            y[k, row] = y_from[k, i]
            r[k, row] = r_from[k, i]
            ok[k, row] = ok_from[k, i]
            for c in range(h.shape[2]):
                h[k, row, c] = h_from[k, i, c]
    return first + m


@compiled
def _compass_samples(m, compass, runs):
    """(times (C,), raw headings (K, C), available (K, C), field decisions (K, C), log indices
    (C,)) of block m's compass samples (``compass``: the log's, :func:`compass_arguments`)."""
    offsets, index, times, headings, field_ok = compass
    samples = index[offsets[m] : offsets[m + 1]]
    count = samples.shape[0]
    c_time = np.empty(count)
    c_heading = np.empty((runs, count))
    c_available = np.empty((runs, count), dtype=np.bool_)
    c_field = np.empty((runs, count), dtype=np.bool_)
    for c in range(count):
        c_time[c] = times[samples[c]]
        for k in range(runs):
            value = headings[k, samples[c]]
            c_heading[k, c] = value
            c_available[k, c] = math.isfinite(value)
            c_field[k, c] = field_ok[k, samples[c]]
    return c_time, c_heading, c_available, c_field, samples


@compiled
def _gate_compass(y, h, r, ok, core_rows, P, c_field, samples, threshold, accepted):
    """The compass gate on the rows after ``core_rows`` (``filters.gating.gate_compass_rows``;
    P the prior covariance, each compass row tested given the core rows), its
    decisions written into ``accepted`` (K, C) of the log at the
    block's ``samples``; returns the rows (y, h, ok) with every rejected row zeroed and
    invalid."""
    runs, rows = y.shape
    count = rows - core_rows
    if count > 0:
        columns = np.arange(core_rows, rows)
        accept, y, h, ok = gate_rows(y, h, r, ok, columns, P, c_field, threshold)
        for k in range(runs):
            for c in range(count):
                accepted[k, samples[c]] = accept[k, c]
    return y, h, ok


@compiled
def _row_variances(r, ok):
    """(K, m) the rows' variances, 1 for rows without data (``MeasurementRows.noise_variances``:
    their H is zero)."""
    runs, rows = r.shape
    variances = np.empty((runs, rows))
    for k in range(runs):
        for i in range(rows):
            variances[k, i] = r[k, i] if ok[k, i] else 1.0
    return variances


@compiled
def _gate_and_update(x, P, y, h, r, ok, core_rows, c_field, samples, threshold, accepted):
    """:func:`_gate_compass`, then the numpy backend's sequential update (``update_rows``;
    its NIS from the sequential innovations,
    :func:`~fusion_arch.filters.compiled.sequential_rows_nis`, where ``update_rows`` takes it
    from S = H P Hᵀ + R: the same to round-off). Returns (x, P, rows' valid, NIS)."""
    y, h, ok = _gate_compass(y, h, r, ok, core_rows, P, c_field, samples, threshold, accepted)
    # the joint NIS from the sequential innovations (sequential_rows_nis: equal to
    # joint_statistics' to round-off), not from S formed and solved a second time
    x, P, nis = sequential_rows_nis(x, P, y, h, _row_variances(r, ok))
    return x, P, ok, nis


@compiled
def _project(x, nominal, limits, hits) -> None:
    """``FilteringScheme._project_parameters`` in place: each estimate (state column plus the
    ``nominal`` parameter, zero in a total state) clipped onto its bound, each clip counted."""
    bound_index, bounds = limits[2], limits[3]
    for k in range(x.shape[0]):
        for i in range(bound_index.shape[0]):
            index, column = bound_index[i, 0], bound_index[i, 1]
            value = x[k, column] + nominal[k, index]
            if value < bounds[i, 0] or value > bounds[i, 1]:
                x[k, column] = min(max(value, bounds[i, 0]), bounds[i, 1]) - nominal[k, index]
                hits[k] += 1


@compiled
def _gauss_markov(x, P, nominal, duration, limits, total_state) -> None:
    """``FilteringScheme._gauss_markov_step`` in place: each Gauss–Markov parameter reverts to
    its prior mean μ — in the state of a total-state filter, else in the ``nominal`` parameters
    (the error mean decays by the same factor) — and its row and column of P scale by
    a = e^(−Δ/T), plus q²·T/2·(1 − a²) on the diagonal."""
    gauss_markov_index, gauss_markov = limits[0], limits[1]
    runs, n = x.shape
    for g in range(gauss_markov_index.shape[0]):
        index, column = gauss_markov_index[g, 0], gauss_markov_index[g, 1]
        q, correlation_s, prior = gauss_markov[g, 0], gauss_markov[g, 1], gauss_markov[g, 2]
        a = math.exp(-duration / correlation_s)
        added = q * q * correlation_s / 2.0 * -math.expm1(-2.0 * duration / correlation_s)
        for k in range(runs):
            if total_state:
                x[k, column] = prior + (x[k, column] - prior) * a
            else:
                x[k, column] *= a
                nominal[k, index] = prior + (nominal[k, index] - prior) * a
            for j in range(n):
                P[k, column, j] *= a
            for j in range(n):
                P[k, j, column] *= a
            P[k, column, column] += added


@compiled
def _record(kept, pose, P, parameters, first_parameter_column, ok, nis, records) -> None:
    """``Record.record`` of an update into row ``kept`` of the records (−1: not kept): the
    pose covariance ``pose`` (K, 3, 3), parameters (K, 10) and their variances (state
    columns of P from ``first_parameter_column``), the NIS where rows were used, and the number
    used (:func:`_record_variances`)."""
    if kept < 0:
        return
    runs, count = parameters.shape
    variances = np.empty((runs, count))
    for k in range(runs):
        for i in range(count):
            variances[k, i] = P[k, first_parameter_column + i, first_parameter_column + i]
    _record_variances(kept, pose, parameters, variances, ok, nis, records)


@compiled
def _record_variances(kept, pose, parameters, variances, ok, nis, records) -> None:
    """:func:`_record` with the parameters' ``variances`` (K, 10) given: standard deviations
    √max(variance, 0)."""
    if kept < 0:
        return
    pose_covariance, kept_parameters, parameter_std, kept_nis, dof = records
    for k in range(parameters.shape[0]):
        used = 0
        for i in range(ok.shape[1]):
            if ok[k, i]:
                used += 1
        for i in range(3):
            for j in range(3):
                pose_covariance[k, kept, i, j] = pose[k, i, j]
        for i in range(parameters.shape[1]):
            kept_parameters[k, kept, i] = parameters[k, i]
            parameter_std[k, kept, i] = math.sqrt(max(variances[k, i], 0.0))
        kept_nis[k, kept] = nis[k] if used > 0 else np.nan
        dof[k, kept] = used


@compiled
def _transform_column(state, n):
    """(K, n) c of T(ŝ) = I + c e_θᵀ (``schemes.invariant_ekf.transform_column``)."""
    c = np.zeros((state.shape[0], n))
    for k in range(state.shape[0]):
        c[k, 0], c[k, 1] = state[k, 1], -state[k, 0]
        c[k, 3], c[k, 4] = state[k, 4], -state[k, 3]
    return c


@compiled
def _right_inverse_row(row, c) -> None:
    """A row of M ← M T⁻¹ in place: column θ less M c (``transform_right_inverse``)."""
    total = 0.0
    for i in range(row.shape[0]):
        total += row[i] * c[i]
    row[2] -= total


@compiled
def _invariant_transition(phi, q, c_end, c_start) -> None:
    """Φ ← T_f Φ T_s⁻¹ and Q ← T_f Q T_fᵀ in place (``InvariantEKF.error_transition``: T M
    adds c ⊗ row θ of M; M T⁻¹ subtracts M c from column θ; M Tᵀ adds column θ of M ⊗ c)."""
    runs, n = c_end.shape
    for k in range(runs):
        for matrix in (phi, q):
            for i in range(n):
                if c_end[k, i] != 0.0:
                    for j in range(n):
                        matrix[k, i, j] += c_end[k, i] * matrix[k, 2, j]
        for i in range(n):
            _right_inverse_row(phi[k, i], c_start[k])
            for j in range(n):
                q[k, i, j] += q[k, i, 2] * c_end[k, j]


@compiled
def _additive_pose_covariance(P, c):
    """(K, 3, 3) the pose block of T⁻¹ P T⁻ᵀ (``InvariantEKF.output_pose_covariance``)."""
    runs, n = c.shape
    out = np.empty((runs, 3, 3))
    rows = np.empty((3, n))
    for k in range(runs):
        for i in range(3):
            for j in range(n):
                rows[i, j] = P[k, i, j] - c[k, i] * P[k, 2, j]
        for i in range(3):
            for j in range(3):
                out[k, i, j] = rows[i, j] - rows[i, 2] * c[k, j]
    return out


@compiled
def _predict(x, P, F, Q) -> None:
    """The numpy backend's predict in place, P ← sym(F P Fᵀ + Q); x ← F x (the indirect
    filters) — the direct filter passes its own x⁻ and keeps it."""
    for k in range(x.shape[0]):
        x[k] = F[k] @ x[k]
        _covariance_predict(P, F, Q, k)


@compiled
def _covariance_predict(P, F, Q, k) -> None:
    n = P.shape[1]
    prior = F[k] @ P[k] @ F[k].T + Q[k]
    for i in range(n):
        for j in range(n):
            P[k, i, j] = 0.5 * (prior[i, j] + prior[j, i])


@compiled
def _sparse_covariance_predict(P, F, Q, k) -> None:
    """P[k] ← sym(F P Fᵀ + Q) of run k through F's rows that differ from the identity's, each
    a sum over that row's non-zero entries: G = F P changes only those rows of P, and G Fᵀ only
    those columns of G. For the direct model's F (the identity but for v += a Δ and the count
    phases' few entries) that is a few hundred multiply-adds instead of two dense 20×20
    products; equal to them to round-off (``tests/schemes/test_compiled_loop.py``)."""
    n = P.shape[1]
    f = F[k]
    rows = np.empty(n, dtype=np.int64)
    starts = np.zeros(n + 1, dtype=np.int64)
    columns = np.empty(n * n, dtype=np.int64)
    values = np.empty(n * n)
    count, used = 0, 0
    for i in range(n):
        unit = True
        for c in range(n):
            if f[i, c] != (1.0 if c == i else 0.0):
                unit = False
                break
        if unit:
            continue
        for c in range(n):
            if f[i, c] != 0.0:
                columns[used] = c
                values[used] = f[i, c]
                used += 1
        rows[count] = i
        count += 1
        starts[count] = used
    p = P[k]
    g = p.copy()
    for r in range(count):
        i = rows[r]
        g[i, :] = 0.0
        for e in range(starts[r], starts[r + 1]):
            value, source = values[e], columns[e]
            for j in range(n):
                g[i, j] += value * p[source, j]
    out = g.copy()
    for i in range(n):
        for r in range(count):
            total = 0.0
            for e in range(starts[r], starts[r + 1]):
                total += g[i, columns[e]] * values[e]
            out[i, rows[r]] = total
    q = Q[k]
    for i in range(n):
        for j in range(i, n):
            value = 0.5 * ((out[i, j] + q[i, j]) + (out[j, i] + q[j, i]))
            p[i, j] = value
            p[j, i] = value


@compiled
def _block(log, a, b):
    """The block's contiguous (raw (K, J, 5), available (K, J, 3), dt, time (J,)) and its
    length Σ Δt [s]."""
    raw, available, dt, time = log
    dt_b = np.ascontiguousarray(dt[a:b])
    duration = 0.0
    for j in range(dt_b.shape[0]):
        duration += dt_b[j]
    return (
        np.ascontiguousarray(raw[:, a:b]),
        np.ascontiguousarray(available[:, a:b]),
        dt_b,
        np.ascontiguousarray(time[a:b]),
        duration,
    )


@compiled
def _feed_forward(
    x,
    start_error,
    nav,
    final,
    states,
    p,
    trajectory,
    increments,
    pose_out,
    degraded_out,
    output_position,
    a,
    b,
) -> None:
    """``IndirectFeedforward.correct``: the navigation runs on (``nav`` ← ``final``); each step's
    output pose is the navigation's plus the pose part of δ̂ at the block's start
    (``start_error``) propagated to it, the update step's the navigation plus the posterior
    ``x`` (``apply_correction``), headings wrapped."""
    before, speed, dt_b, turn, heading_source, speed_source, ins_source = trajectory
    encoder_speed, encoder_rate, accel_increment, raw_b, track = increments
    runs = x.shape[0]
    errors = propagated_errors(
        before,
        speed,
        dt_b,
        turn,
        heading_source,
        speed_source,
        ins_source,
        encoder_speed,
        encoder_rate,
        accel_increment,
        raw_b,
        p,
        track,
        np.ascontiguousarray(start_error[:, :_N_NAV]),
        np.ascontiguousarray(start_error[:, _N_NAV : _N_NAV + p.shape[1]]),
    )
    for k in range(runs):
        for i in range(_N_NAV):
            nav[k, i] = final[k, i]
        for j in range(b - a):
            row = output_position[a + j]
            if row >= 0:
                for i in range(3):
                    pose_out[k, row, i] = states[k, j, i] + errors[k, j, i]
                pose_out[k, row, 2] = _wrap(pose_out[k, row, 2])
                degraded_out[k, row] = (
                    heading_source[k, j] != 0 or speed_source[k, j] != 0 or ins_source[k, j] != 0
                )
        row = output_position[b - 1]
        if row >= 0:
            for i in range(3):
                pose_out[k, row, i] = final[k, i] + x[k, i]
            pose_out[k, row, 2] = _wrap(pose_out[k, row, 2])


@compiled
def indirect_feedback_loop(
    log,
    starts,
    compass,
    belief,
    nominal_track,
    transition_noise,
    random_walk,
    velocity_noise,
    rate_noise,
    compass_model,
    limits,
    outputs,
    records,
    time_constant_s,
    invariant,
    feedforward,
):
    """Every filter interval of an ``indirect_feedback`` run (module docstring), or of an
    ``invariant_ekf`` one where ``invariant``: the right-invariant coordinates ζ = T δ with
    T = I + c e_θᵀ (``schemes.invariant_ekf``: Φ_ζ = T_f Φ T_s⁻¹, Q_ζ = T_f Q T_fᵀ,
    H_ζ = H T_f⁻¹, the SE(2) retraction, the additive pose covariance T⁻¹ P T⁻ᵀ recorded), or
    of an ``indirect_feedforward`` one where ``feedforward``: nothing fed back or reset, the
    navigation runs on; the output is the navigation plus the error estimate of the block's
    start propagated step by step (:func:`~fusion_arch.nav.compiled.propagated_errors`), and at
    the update the navigation plus the posterior estimate; the parameters recorded p + δp̂.

    ``log`` (raw (K, T, 5), available (K, T, 3), dt, time (T,)) on the navigation grid;
    ``starts`` (M + 1,) the blocks' first steps and T; ``compass`` the log's compass samples
    (:func:`compass_arguments`); ``belief`` (mean (K, n), covariance (K, n, n), navigation state
    (K, 5), parameters (K, 10), previous rate (K,)) at the start. The models' figures:
    ``transition_noise`` (σ_enc [m/s], N_g, N_a, the count-phase variance [m²]),
    ``random_walk`` (10,), ``velocity_noise`` (tick variance, white variance, standstill white
    variance, across ratio), ``rate_noise`` (N_g, tick length [m], white variance, standstill
    white variance), ``compass_model`` (variance [rad²], the χ² gate threshold or −1, the
    b_compass parameter index, its error column). ``limits``, ``outputs``, ``records``:
    :func:`limit_arguments`, :func:`output_arguments` (the output track on the navigation grid);
    ``time_constant_s``: ``models.base.low_pass``'s.

    Returns the final (mean, covariance, state, parameters, previous rate), (K,) healthy, (K,)
    bound hits and whether every compass instant lay inside its block."""
    x, P, nav, p, rate = belief
    x, P, nav, p, rate = x.copy(), P.copy(), nav.copy(), p.copy(), rate.copy()
    runs, n = x.shape
    healthy = np.ones(runs, dtype=np.bool_)
    hits = np.zeros(runs, dtype=np.int64)
    pose_out, degraded_out, accepted, output_position, record_position = outputs
    tick_variance, white_variance = velocity_noise[0], velocity_noise[1]
    still_variance, across_ratio = velocity_noise[2], velocity_noise[3]
    bias_index, bias_column = int(compass_model[2]), int(compass_model[3])
    for m in range(starts.shape[0] - 1):
        a, b = starts[m], starts[m + 1]
        steps = b - a
        raw_b, available_b, dt_b, time_b, duration = _block(log, a, b)
        _gauss_markov(x, P, p, duration, limits, False)
        # navigate
        (
            states,
            speed,
            encoder_speed,
            encoder_rate,
            gyro_increment,
            accel_increment,
            turn,
            track,
            heading_source,
            speed_source,
            ins_source,
        ) = navigate(nav, raw_b, available_b, dt_b, p, nominal_track)
        before = np.empty((runs, steps, 5))
        for k in range(runs):
            before[k, 0] = nav[k]
            for j in range(1, steps):
                before[k, j] = states[k, j - 1]
        final = np.ascontiguousarray(states[:, steps - 1])
        heading = np.ascontiguousarray(final[:, 2])
        # predict
        phi, q = error_state_transition(
            before,
            speed,
            dt_b,
            turn,
            heading_source,
            speed_source,
            ins_source,
            encoder_speed,
            encoder_rate,
            accel_increment,
            raw_b,
            p,
            track,
            transition_noise[0],
            transition_noise[1],
            transition_noise[2],
            random_walk,
            np.ascontiguousarray(raw_b[:, :, 0]),
            np.ascontiguousarray(raw_b[:, :, 1]),
            np.ascontiguousarray(available_b[:, :, 0]),
            heading,
            transition_noise[3],
        )
        if invariant:
            c_end = _transform_column(final, n)
            _invariant_transition(phi, q, c_end, _transform_column(nav, n))
        start_error = x.copy() if feedforward else x  # δ̂ at the block's start
        _predict(x, P, phi, q)
        # measure
        v_y, v_h, v_r, v_ok = velocity_model_rows(
            final,
            p,
            final,
            p,
            raw_b,
            available_b,
            dt_b,
            nominal_track,
            x,
            tick_variance,
            white_variance,
            still_variance,
            across_ratio,
        )
        w_y, w_h, w_r, w_ok = rate_model_rows(
            p,
            p,
            raw_b,
            available_b,
            dt_b,
            before,
            states,
            turn,
            ins_source,
            nav,
            x,
            rate,
            nominal_track,
            rate_noise[0],
            rate_noise[1],
            rate_noise[2],
            rate_noise[3],
        )
        rate = smoothed_gyro_rate(
            available_b, dt_b, gyro_increment, rate, math.exp(-duration / time_constant_s)
        )
        c_time, c_heading, c_available, c_field, samples = _compass_samples(m, compass, runs)
        c_y, c_h, c_r, c_ok, inside = compass_model_rows(
            heading,
            turn,
            heading_source,
            encoder_rate,
            raw_b,
            dt_b,
            time_b,
            p,
            track,
            c_time,
            x,
            c_heading,
            c_available,
            bias_index,
            bias_column,
            compass_model[0],
        )
        if not inside:
            return x, P, nav, p, rate, healthy, hits, False
        rows = _INDIRECT_CORE_ROWS + samples.shape[0]
        y, h = np.empty((runs, rows)), np.empty((runs, rows, n))
        r, ok = np.empty((runs, rows)), np.empty((runs, rows), dtype=np.bool_)
        first = _append_rows(y, h, r, ok, 0, v_y, v_h, v_r, v_ok)
        first = _append_rows(y, h, r, ok, first, w_y, w_h, w_r, w_ok)
        _append_rows(y, h, r, ok, first, c_y, c_h, c_r, c_ok)
        if invariant:
            for k in range(runs):
                for i in range(rows):
                    _right_inverse_row(h[k, i], c_end[k])
        # gate and update
        x, P, ok, nis = _gate_and_update(
            x, P, y, h, r, ok, _INDIRECT_CORE_ROWS, c_field, samples, compass_model[1], accepted
        )
        healthy &= finite_beliefs(x, P, 1e-12)
        _project(x, p, limits, hits)
        if feedforward:
            _feed_forward(
                x,
                start_error,
                nav,
                final,
                states,
                p,
                (before, speed, dt_b, turn, heading_source, speed_source, ins_source),
                (encoder_speed, encoder_rate, accel_increment, raw_b, track),
                pose_out,
                degraded_out,
                output_position,
                a,
                b,
            )
            corrected = p.copy()
            for k in range(runs):
                for i in range(p.shape[1]):
                    corrected[k, i] = p[k, i] + x[k, _N_NAV + i]
            pose_covariance = np.ascontiguousarray(P[:, :3, :3])
            _record(record_position[m], pose_covariance, P, corrected, _N_NAV, ok, nis, records)
            continue
        # correct: feedback and reset (the count phases keep their estimate)
        if invariant:
            nav = se2_retract(final, x)
        for k in range(runs):
            for i in range(p.shape[1]):
                p[k, i] = p[k, i] + x[k, _N_NAV + i]
            if not invariant:
                for i in range(_N_NAV):
                    nav[k, i] = final[k, i] + x[k, i]
                nav[k, 2] = _wrap(nav[k, 2])
            for i in range(_N_CORE):
                x[k, i] = 0.0
            for j in range(steps):
                row = output_position[a + j]
                if row >= 0:
                    for i in range(3):
                        pose_out[k, row, i] = states[k, j, i]
                    degraded_out[k, row] = (
                        heading_source[k, j] != 0
                        or speed_source[k, j] != 0
                        or ins_source[k, j] != 0
                    )
            row = output_position[b - 1]
            if row >= 0:
                for i in range(3):
                    pose_out[k, row, i] = nav[k, i]
        if invariant:
            pose_covariance = _additive_pose_covariance(P, _transform_column(nav, n))
        else:
            pose_covariance = np.ascontiguousarray(P[:, :3, :3])
        _record(record_position[m], pose_covariance, P, p, _N_NAV, ok, nis, records)
    return x, P, nav, p, rate, healthy, hits, True


@compiled
def _pose_rows_transform(P, f, scratch):
    """P ← F P Fᵀ in place for F = ``f`` of :func:`~fusion_arch.nav.compiled.pose_advance`: the
    identity but for the pose rows 0–2, whose entries are non-zero in the columns x, y, θ, v, ω
    (0–4) only. The rows first (F P), then the columns ((F P) Fᵀ), each over those 5 columns
    (3 × 5 × n products each way, where the dense 3 × 16 by 16 × n products took two BLAS calls
    and two allocations per update; the compiled-loop tests hold it to the Python loop's dense
    product, 1e-9)."""
    n = P.shape[0]
    for i in range(3):
        for j in range(n):
            acc = 0.0
            for c in range(_POSE_COLUMNS):
                acc += f[i, c] * P[c, j]
            scratch[i, j] = acc
    for i in range(3):
        for j in range(n):
            P[i, j] = scratch[i, j]
    for j in range(n):
        for i in range(3):
            acc = 0.0
            for c in range(_POSE_COLUMNS):
                acc += P[j, c] * f[i, c]
            scratch[i, j] = acc
    for j in range(n):
        for i in range(3):
            P[j, i] = scratch[i, j]


@compiled
def direct_filter_loop(
    log,
    starts,
    compass,
    belief,
    nominal_track,
    intervals,
    interval_means,
    interval_available,
    process_noise,
    random_walk,
    wheel_noise,
    gyro_noise_density,
    accel_noise_density,
    compass_model,
    limits,
    outputs,
    records,
    time_constant_s,
):
    """Every filter interval of a ``direct_filter`` run (module docstring).

    ``log``, ``starts``, ``compass``, ``limits``, ``outputs``, ``records`` as for
    :func:`indirect_feedback_loop` (the output track is on the update grid: ``outputs``'
    positions are per update); ``belief`` (mean (K, 20), covariance, smoothed yaw rate (K,),
    smoothed speed (K,)). The interval means of ``nav.direct_model.aggregate_intervals``:
    ``intervals`` (start time, duration) (M, 2), ``interval_means`` (9, K, M) (encoder left,
    right, gyro rate, accel x, y, encoder, gyro, accel coverage, encoder sample factor),
    ``interval_available`` (3, K, M) (encoders, gyro, accelerometer). ``process_noise`` (jerk,
    angular-acceleration densities, count-phase variance [m²]), ``random_walk`` (10,),
    ``wheel_noise`` (tick variance, white variance, standstill white variance),
    ``compass_model`` (variance [rad²], χ² gate threshold or −1, b_compass state column).

    Returns the final (mean, covariance, smoothed rate, smoothed speed), (K,) healthy and
    (K,) bound hits."""
    x, P, smoothed_rate, smoothed_speed = belief
    x, P = x.copy(), P.copy()
    smoothed_rate, smoothed_speed = smoothed_rate.copy(), smoothed_speed.copy()
    runs, n = x.shape
    healthy = np.ones(runs, dtype=np.bool_)
    hits = np.zeros(runs, dtype=np.int64)
    no_nominal = np.zeros((runs, random_walk.shape[0]))
    pose_out, degraded_out, accepted, output_position, record_position = outputs
    bias_column = int(compass_model[2])
    changed = np.empty((3, n))
    for m in range(starts.shape[0] - 1):
        a, b = starts[m], starts[m + 1]
        raw_b, available_b, dt_b, _, _ = _block(log, a, b)
        start_time, duration = intervals[m, 0], intervals[m, 1]
        means = np.ascontiguousarray(interval_means[:, :, m])
        have = np.ascontiguousarray(interval_available[:, :, m])
        _gauss_markov(x, P, no_nominal, duration, limits, True)
        # predict
        prior, F, Q = direct_prediction(
            x,
            duration,
            process_noise[0],
            process_noise[1],
            random_walk,
            np.ascontiguousarray(raw_b[:, :, 0]),
            np.ascontiguousarray(raw_b[:, :, 1]),
            np.ascontiguousarray(available_b[:, :, 0]),
            dt_b,
            process_noise[2],
        )
        x = prior
        for k in range(runs):
            _sparse_covariance_predict(P, F, Q, k)
        # measure
        e_y, e_h, e_r, e_ok = wheel_speed_rows(
            x,
            nominal_track,
            smoothed_rate,
            smoothed_speed,
            True,
            np.ascontiguousarray(means[5]),
            duration,
            np.ascontiguousarray(means[0]),
            np.ascontiguousarray(means[1]),
            np.ascontiguousarray(have[0]),
            np.ascontiguousarray(means[8]),
            np.ascontiguousarray(raw_b[:, :, 0]),
            np.ascontiguousarray(raw_b[:, :, 1]),
            available_b,
            wheel_noise[0],
            wheel_noise[1],
            wheel_noise[2],
        )
        g_y, g_h, g_r, g_ok = gyro_rows(
            x,
            np.ascontiguousarray(means[2]),
            np.ascontiguousarray(means[6]),
            duration,
            np.ascontiguousarray(have[1]),
            gyro_noise_density,
        )
        a_y, a_h, a_r, a_ok = accelerometer_rows(
            x,
            np.ascontiguousarray(means[3]),
            np.ascontiguousarray(means[4]),
            np.ascontiguousarray(means[7]),
            duration,
            np.ascontiguousarray(have[2]),
            accel_noise_density,
        )
        c_time, c_heading, c_available, c_field, samples = _compass_samples(m, compass, runs)
        c_y, c_h, c_r, c_ok = direct_compass_rows(
            x, start_time, c_time, c_heading, c_available, bias_column, compass_model[0]
        )
        rows = _DIRECT_CORE_ROWS + samples.shape[0]
        y, h = np.empty((runs, rows)), np.empty((runs, rows, n))
        r, ok = np.empty((runs, rows)), np.empty((runs, rows), dtype=np.bool_)
        first = _append_rows(y, h, r, ok, 0, e_y, e_h, e_r, e_ok)
        first = _append_rows(y, h, r, ok, first, g_y, g_h, g_r, g_ok)
        first = _append_rows(y, h, r, ok, first, a_y, a_h, a_r, a_ok)
        _append_rows(y, h, r, ok, first, c_y, c_h, c_r, c_ok)
        # gate and update
        x, P, ok, nis = _gate_and_update(
            x, P, y, h, r, ok, _DIRECT_CORE_ROWS, c_field, samples, compass_model[1], accepted
        )
        healthy &= finite_beliefs(x, P, 1e-12)
        _project(x, no_nominal, limits, hits)
        # correct: the pose along the arc of the posterior v, ω; F P Fᵀ through the pose rows
        core = np.ascontiguousarray(x[:, :_DIRECT_CORE])
        moved, f = pose_advance(core, duration)
        keep = math.exp(-duration / time_constant_s)
        for k in range(runs):
            for i in range(_DIRECT_CORE):
                x[k, i] = moved[k, i]
            smoothed_rate[k] = keep * smoothed_rate[k] + (1.0 - keep) * moved[k, 4]
            smoothed_speed[k] = keep * smoothed_speed[k] + (1.0 - keep) * moved[k, 3]
            _pose_rows_transform(P[k], f[k], changed)
            row = output_position[m]
            if row >= 0:
                for i in range(3):
                    pose_out[k, row, i] = x[k, i]
                degraded_out[k, row] = not (have[0, k] and have[1, k])
        pose_covariance = np.ascontiguousarray(P[:, :3, :3])
        parameters = np.ascontiguousarray(x[:, 6:16])
        _record(record_position[m], pose_covariance, P, parameters, 6, ok, nis, records)
    return x, P, smoothed_rate, smoothed_speed, healthy, hits


#: the pre-filter's state columns (``schemes.direct_prefilter.PREFILTER_STATE``): position,
#: the dead-reckoning filter (v, ω, θ_D, θ_D,s and its consider wheel calibration), the inertial
#: filter (θ_I, θ_I,s, b_g, b_c, v_I, b_ax), then the four count phases
_PX, _PY, _PV, _PW, _PTD, _PTDS, _PSL, _PSR, _PSD = range(9)
_PTI, _PTIS, _PBG, _PBC, _PVI, _PBA = range(9, 15)
_PREFILTER_CORE = 15


@compiled
def _prefilter_prediction(x, duration, means, have, scales, noise, raw_b, available_b, dt_b):
    """(x⁻, F, Q) of ``DirectPrefilter.predict``: both filters' time updates over the interval
    (no coupling), the count phases appended (``count_phase.with_count_phases``); x⁻ = F x plus
    the corrected gyro and accelerometer integrals where the interval has them. ``noise``:
    (q_a, q_α, N_g, gyro outage rate, N_a, accelerometer outage, walks of b_g, b_c, b_ax, the
    count-phase variance)."""
    runs, n = x.shape
    F = np.zeros((runs, _PREFILTER_CORE, _PREFILTER_CORE))
    Q = np.zeros((runs, _PREFILTER_CORE, _PREFILTER_CORE))
    for k in range(runs):
        for i in range(_PREFILTER_CORE):
            F[k, i, i] = 1.0
        F[k, _PTDS, _PTDS] = 0.0
        F[k, _PTDS, _PTD] = 1.0
        F[k, _PTIS, _PTIS] = 0.0
        F[k, _PTIS, _PTI] = 1.0
        gyro_ok, accel_ok = have[1, k], have[2, k]
        F[k, _PTI, _PBG] = duration if gyro_ok else 0.0
        F[k, _PVI, _PBA] = duration if accel_ok else 0.0
        Q[k, _PV, _PV] = noise[0] ** 2 * duration
        Q[k, _PW, _PW] = noise[1] ** 2 * duration
        Q[k, _PTI, _PTI] = noise[2] ** 2 * duration if gyro_ok else (noise[3] * duration) ** 2
        Q[k, _PBG, _PBG] = noise[6] ** 2 * duration
        Q[k, _PBC, _PBC] = noise[7] ** 2 * duration
        Q[k, _PVI, _PVI] = noise[4] ** 2 * duration if accel_ok else (noise[5] * duration) ** 2
        Q[k, _PBA, _PBA] = noise[8] ** 2 * duration
    F, Q = count_phase_transition(
        F,
        Q,
        np.ascontiguousarray(raw_b[:, :, 0]),
        np.ascontiguousarray(raw_b[:, :, 1]),
        np.ascontiguousarray(available_b[:, :, 0]),
        dt_b,
        np.zeros((runs, 10)),
        np.zeros(runs),
        noise[9],
        False,
    )
    prior = np.empty((runs, n))
    for k in range(runs):
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += F[k, i, j] * x[k, j]
            prior[k, i] = acc
        if have[1, k]:
            prior[k, _PTI] += scales[0, k] * means[2, k] * duration
        if have[2, k]:
            prior[k, _PVI] += scales[1, k] * means[3, k] * duration
    return prior, F, Q


@compiled
def _prefilter_wheel_rows(x, nominal_track, duration, means, have, encoder_speed_std):
    """(innovation, H, variance, valid) (K, 2) of ``DeadReckoningWheelSpeeds.measure``: raw
    interval-mean wheel speeds r_L,R = (v ∓ ω b/2)/(1 + s_L,R) − (ε_e − ε_s)/ΔT (the phases where
    the encoder covers the interval), invalid rows zero."""
    runs, n = x.shape
    y = np.zeros((runs, 2))
    h = np.zeros((runs, 2, n))
    r = np.empty((runs, 2))
    ok = np.empty((runs, 2), dtype=np.bool_)
    half_nominal = 0.5 * nominal_track
    for k in range(runs):
        valid = have[0, k]
        variance = encoder_speed_std**2 * means[8, k]
        per_second = 1.0 / duration if means[5, k] >= 1.0 - 1e-9 else 0.0
        half = (1.0 + x[k, _PSD]) * half_nominal
        for row in range(2):
            r[k, row] = variance
            ok[k, row] = valid
            if not valid:
                continue
            sign = -1.0 if row == 0 else 1.0
            scale = _PSL if row == 0 else _PSR
            one = 1.0 + x[k, scale]
            predicted = (x[k, _PV] + sign * x[k, _PW] * half) / one
            h[k, row, _PV] = 1.0 / one
            h[k, row, _PW] = sign * half / one
            h[k, row, _PSD] = sign * x[k, _PW] * half_nominal / one
            h[k, row, scale] = -predicted / one
            start, end = _PREFILTER_CORE + row, _PREFILTER_CORE + 2 + row
            h[k, row, start] = per_second
            h[k, row, end] = -per_second
            predicted -= per_second * (x[k, end] - x[k, start])
            y[k, row] = means[row, k] - predicted
    return y, h, r, ok


@compiled
def _prefilter_compass_rows(x, start_time, duration, times, headings, available, variance):
    """(innovation, H, variance, valid) (K, C) of ``models.compass.CompassHeading`` on a
    ``PrefilterContext``: the inertial heading θ_I,s + f (θ_I − θ_I,s), f = (t_c − t_s)/ΔT,
    H = (1 − f) e_θI,s + f e_θI − e_bc, y = wrap(ψ_raw + b̂_c − θ_I(t_c)); unavailable rows zero
    and invalid."""
    runs, n = x.shape
    count = times.shape[0]
    y = np.zeros((runs, count))
    h = np.zeros((runs, count, n))
    r = np.full((runs, count), variance)
    for k in range(runs):
        for c in range(count):
            if not available[k, c]:
                continue
            f = (times[c] - start_time) / duration
            h[k, c, _PTIS] = 1.0 - f
            h[k, c, _PTI] = f
            h[k, c, _PBC] -= 1.0
            heading = x[k, _PTIS] + f * (x[k, _PTI] - x[k, _PTIS])
            y[k, c] = _wrap(headings[k, c] + x[k, _PBC] - heading)
    return y, h, r, available.copy()


@compiled
def _prefilter_fusion(x, P, weights, duration):
    """``DirectPrefilter.correct`` in place on one run's x (n,), P (n, n) and fusion weights
    (2,) (heading, speed) of the last fusion: θ_D ← θ_D,s + ω ΔT (one row and one column
    operation on P); the covariance weights w = P_II/(P_DD + P_II) of heading and speed; the
    position along the arc of the fused speed and headings, M P Mᵀ through the two position
    rows (M = I + m, m's columns v, v_I, θ_D,s, θ_I,s, θ_D, θ_I). Returns the fused heading at
    the interval's end."""
    n = x.shape[0]
    x[_PTD] = x[_PTDS] + duration * x[_PW]
    for j in range(n):
        P[_PTD, j] = P[_PTDS, j] + duration * P[_PW, j]
    for i in range(n):
        P[i, _PTD] = P[i, _PTDS] + duration * P[i, _PW]
    previous = weights[0]
    heading_weight = P[_PTI, _PTI] / max(P[_PTD, _PTD] + P[_PTI, _PTI], 1e-300)
    speed_weight = P[_PVI, _PVI] / max(P[_PV, _PV] + P[_PVI, _PVI], 1e-300)
    heading_start = previous * x[_PTDS] + (1.0 - previous) * x[_PTIS]
    heading_end = heading_weight * x[_PTD] + (1.0 - heading_weight) * x[_PTI]
    speed = speed_weight * x[_PV] + (1.0 - speed_weight) * x[_PVI]
    distance, turn = speed * duration, heading_end - heading_start
    half = 0.5 * turn
    along = heading_start + half
    c, s = math.cos(along), math.sin(along)
    sinc = _sinc(half)
    d_distance = (sinc * c, sinc * s)
    d_heading = (-distance * sinc * s, distance * sinc * c)
    derivative = _sinc_derivative(half)
    d_turn = (
        distance * (0.5 * derivative * c - 0.5 * sinc * s),
        distance * (0.5 * derivative * s + 0.5 * sinc * c),
    )
    columns = (_PV, _PVI, _PTDS, _PTIS, _PTD, _PTI)
    m = np.zeros((2, 6))
    for i in range(2):
        m[i, 0] = d_distance[i] * (duration * speed_weight)
        m[i, 1] = d_distance[i] * (duration * (1.0 - speed_weight))
        m[i, 2] = (d_heading[i] - d_turn[i]) * previous
        m[i, 3] = (d_heading[i] - d_turn[i]) * (1.0 - previous)
        m[i, 4] = d_turn[i] * heading_weight
        m[i, 5] = d_turn[i] * (1.0 - heading_weight)
    factor = distance * sinc
    x[_PX] += factor * c
    x[_PY] += factor * s
    rows = np.empty((2, n))
    for i in range(2):
        for j in range(n):
            acc = 0.0
            for e in range(6):
                acc += m[i, e] * P[columns[e], j]
            rows[i, j] = acc
    for i in range(2):
        for j in range(n):
            P[i, j] += rows[i, j]
    added = np.empty((n, 2))
    for j in range(n):
        for i in range(2):
            acc = 0.0
            for e in range(6):
                acc += P[j, columns[e]] * m[i, e]
            added[j, i] = acc
    for j in range(n):
        for i in range(2):
            P[j, i] += added[j, i]
    weights[0], weights[1] = heading_weight, speed_weight
    return heading_end


@compiled
def direct_prefilter_loop(
    log,
    starts,
    compass,
    belief,
    nominal_track,
    intervals,
    interval_means,
    interval_available,
    process_noise,
    scales,
    encoder_speed_std,
    compass_model,
    consider,
    parameter_columns,
    limits,
    outputs,
    records,
):
    """Every filter interval of a ``direct_prefilter`` run (module docstring).

    ``log``, ``starts``, ``compass``, ``limits``, ``outputs``, ``records`` as for
    :func:`direct_filter_loop` (the output track on the update grid), and its interval means
    ``intervals``, ``interval_means``, ``interval_available``; ``belief`` (mean (K, 19),
    covariance, fusion weights (K, 2), prior parameters (K, 10)). ``process_noise``: the
    figures of :func:`_prefilter_prediction`; ``scales`` (2, K) the gyro's and the
    accelerometer's 1 + s at their prior means; ``encoder_speed_std`` [m/s]; ``compass_model``
    (variance [rad²], χ² gate threshold or −1); ``consider`` (19,) the Schmidt consider states
    of the joint update (``filters.compiled.joint_update``); ``parameter_columns`` (P, 2) the
    (parameter index, state column) of the parameters the state holds (the others are recorded
    at their prior mean with variance 0).

    Returns the final (mean, covariance, weights), (K,) healthy and (K,) bound hits."""
    x, P, weights, prior = belief
    x, P, weights = x.copy(), P.copy(), weights.copy()
    runs, n = x.shape
    healthy = np.ones(runs, dtype=np.bool_)
    hits = np.zeros(runs, dtype=np.int64)
    no_nominal = np.zeros((runs, prior.shape[1]))
    pose_out, degraded_out, accepted, output_position, record_position = outputs
    pose = np.empty((runs, 3, 3))
    parameters = np.empty_like(prior)
    variances = np.empty_like(prior)
    for m in range(starts.shape[0] - 1):
        a, b = starts[m], starts[m + 1]
        raw_b, available_b, dt_b, _, _ = _block(log, a, b)
        start_time, duration = intervals[m, 0], intervals[m, 1]
        means = np.ascontiguousarray(interval_means[:, :, m])
        have = np.ascontiguousarray(interval_available[:, :, m])
        _gauss_markov(x, P, no_nominal, duration, limits, True)
        x, F, Q = _prefilter_prediction(
            x, duration, means, have, scales, process_noise, raw_b, available_b, dt_b
        )
        for k in range(runs):
            _sparse_covariance_predict(P, F, Q, k)
        w_y, w_h, w_r, w_ok = _prefilter_wheel_rows(
            x, nominal_track, duration, means, have, encoder_speed_std
        )
        c_time, c_heading, c_available, c_field, samples = _compass_samples(m, compass, runs)
        c_y, c_h, c_r, c_ok = _prefilter_compass_rows(
            x, start_time, duration, c_time, c_heading, c_available, compass_model[0]
        )
        rows = 2 + samples.shape[0]
        y, h = np.empty((runs, rows)), np.empty((runs, rows, n))
        r, ok = np.empty((runs, rows)), np.empty((runs, rows), dtype=np.bool_)
        first = _append_rows(y, h, r, ok, 0, w_y, w_h, w_r, w_ok)
        _append_rows(y, h, r, ok, first, c_y, c_h, c_r, c_ok)
        y, h, ok = _gate_compass(y, h, r, ok, 2, P, c_field, samples, compass_model[1], accepted)
        variance = _row_variances(r, ok)
        noise = np.zeros((runs, rows, rows))
        for k in range(runs):
            for i in range(rows):
                noise[k, i, i] = variance[k, i]
        x, P, _, nis, _ = joint_update(x, P, y, h, noise, consider, False, 0.0)
        healthy &= finite_beliefs(x, P, 1e-12)
        _project(x, no_nominal, limits, hits)
        row = output_position[m]
        for k in range(runs):
            heading_end = _prefilter_fusion(x[k], P[k], weights[k], duration)
            if row >= 0:
                pose_out[k, row, 0] = x[k, _PX]
                pose_out[k, row, 1] = x[k, _PY]
                pose_out[k, row, 2] = _wrap(heading_end)
                degraded_out[k, row] = not (have[0, k] and have[1, k])
        kept = record_position[m]
        if kept < 0:
            continue
        for k in range(runs):
            w = weights[k, 0]
            for i in range(2):
                for j in range(2):
                    pose[k, i, j] = P[k, i, j]
                fused = w * P[k, i, _PTD] + (1.0 - w) * P[k, i, _PTI]
                pose[k, i, 2] = fused
                pose[k, 2, i] = w * P[k, _PTD, i] + (1.0 - w) * P[k, _PTI, i]
            on_td = w * P[k, _PTD, _PTD] + (1.0 - w) * P[k, _PTI, _PTD]
            on_ti = w * P[k, _PTD, _PTI] + (1.0 - w) * P[k, _PTI, _PTI]
            pose[k, 2, 2] = w * on_td + (1.0 - w) * on_ti
            for i in range(prior.shape[1]):
                parameters[k, i] = prior[k, i]
                variances[k, i] = 0.0
            for e in range(parameter_columns.shape[0]):
                index, column = parameter_columns[e, 0], parameter_columns[e, 1]
                parameters[k, index] = x[k, column]
                variances[k, index] = P[k, column, column]
        _record_variances(kept, pose, parameters, variances, ok, nis, records)
    return x, P, weights, healthy, hits


# ------------------------------------------------------------------ the loops' arguments
@dataclass(frozen=True)
class SharedArguments:
    """What every loop takes besides its scheme's own figures: the log on the grid
    (:func:`log_arguments`), the blocks' ``starts``, the ``compass`` samples
    (:func:`compass_arguments`), the ``limits`` (:func:`limit_arguments`), the ``outputs`` and
    ``records`` it writes (:func:`output_arguments`, :func:`record_arguments`), the χ² gate's
    ``threshold`` (−1: no innovation gate) and the compass decisions it writes, ``accepted``
    (copied back into the loop's :class:`~fusion_arch.filters.gating.CompassDecisions` by
    :meth:`finish`)."""

    log: tuple[np.ndarray, ...]
    starts: np.ndarray
    compass: tuple[np.ndarray, ...]
    limits: tuple[np.ndarray, ...]
    outputs: tuple
    records: tuple[np.ndarray, ...]
    threshold: float
    accepted: np.ndarray

    @classmethod
    def of(cls, scheme, gating, inputs, blocks, decisions, output, record) -> SharedArguments:
        starts = block_starts(blocks, inputs.steps)
        accepted = contiguous(decisions.accepted, np.bool_)
        probability = gating.chi2_probability
        return cls(
            log=log_arguments(inputs),
            starts=starts,
            compass=compass_arguments(inputs, decisions, starts),
            limits=limit_arguments(scheme),
            outputs=output_arguments(output, record, accepted, len(blocks)),
            records=record_arguments(record),
            threshold=-1.0 if probability is None else chi2_gate_threshold(probability, 1),
            accepted=accepted,
        )

    def finish(self, decisions) -> None:
        """The loop's compass decisions into ``decisions``."""
        decisions.accepted[...] = self.accepted


def belief_arguments(belief, *extra: str) -> tuple[np.ndarray, ...]:
    """(mean, covariance, the ``extra`` entries of ``belief.extra``) as contiguous float64
    arrays: the state a loop takes in and hands back, in that order."""
    return tuple(
        contiguous(a) for a in (belief.mean, belief.covariance, *(belief.extra[n] for n in extra))
    )


#: the per-run interval means the direct loops take, in their order
#: (``nav.direct_model.IntervalMeans.per_run``), and the availability flags
_INTERVAL_MEANS = (
    "encoder_left",
    "encoder_right",
    "gyro_rate",
    "accel_x",
    "accel_y",
    "encoder_coverage",
    "gyro_coverage",
    "accel_coverage",
    "encoder_sample_factor",
)
_INTERVAL_AVAILABLE = ("encoder_available", "gyro_available", "accel_available")


def interval_mean_arguments(means) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(intervals (M, 2) (start time, duration), means (9, K, M) in :data:`_INTERVAL_MEANS`
    order, available (3, K, M)) of the direct schemes' ``IntervalMeans``."""
    return (
        np.ascontiguousarray(np.stack([means.start_time, means.duration], axis=1)),
        np.ascontiguousarray(
            np.stack([means.per_run[n] for n in _INTERVAL_MEANS]), dtype=np.float64
        ),
        np.ascontiguousarray(
            np.stack([means.per_run[n] for n in _INTERVAL_AVAILABLE]), dtype=np.bool_
        ),
    )


def log_arguments(inputs) -> tuple[np.ndarray, ...]:
    """(raw (K, T, 5), available (K, T, 3), dt, time (T,)) of the log's navigation grid."""
    return (
        inputs.raw_integrals(),
        inputs.availability(),
        contiguous(inputs.dt),
        contiguous(inputs.time),
    )


def block_starts(blocks, steps: int) -> np.ndarray:
    """(M + 1,) the blocks' first nav steps, then the number of steps."""
    return np.array([s.start for s in blocks] + [steps], dtype=np.int64)


def compass_arguments(inputs, decisions, starts: np.ndarray) -> tuple[np.ndarray, ...]:
    """(offsets (M + 1,), samples, times (C,), raw headings (K, C), field decisions (K, C)):
    the log's on-grid compass samples of block m, ascending, are
    ``samples[offsets[m]:offsets[m + 1]]`` (what ``NavInputs.compass_samples`` gives per block)."""
    step = np.asarray(inputs.compass_step)
    on_grid = np.flatnonzero(step >= 0).astype(np.int64)
    block = np.searchsorted(starts, step[on_grid], side="right") - 1
    order = np.argsort(block, kind="stable")
    offsets = np.searchsorted(block[order], np.arange(starts.size), side="left")
    return (
        offsets.astype(np.int64),
        on_grid[order],
        contiguous(inputs.compass_time),
        contiguous(inputs.compass_heading),
        contiguous(decisions.field_ok, np.bool_),
    )


def limit_arguments(scheme) -> tuple[np.ndarray, ...]:
    """(Gauss–Markov (parameter index, state column) (G, 2), their (q, T [s], prior mean)
    (G, 3), bounded (parameter index, state column) (B, 2), their (low, high) (B, 2)) of a
    filtering scheme (``_gauss_markov_columns``, ``_bounded_columns``)."""
    gauss_markov = scheme._gauss_markov_columns()
    bounded = scheme._bounded_columns()
    bounds = scheme.filter_settings.parameter_bounds
    if bounded is None:
        bound_index, intervals = np.zeros((0, 2), dtype=np.int64), np.zeros((0, 2))
    else:
        indices, columns = bounded
        bound_index = np.ascontiguousarray(np.stack([indices, columns], axis=1), dtype=np.int64)
        intervals = np.ascontiguousarray(
            np.stack([bounds.lower[indices], bounds.upper[indices]], axis=1)
        )
    return (
        np.array([g[:2] for g in gauss_markov], dtype=np.int64).reshape(-1, 2),
        np.array([g[2:] for g in gauss_markov], dtype=np.float64).reshape(-1, 3),
        bound_index,
        intervals,
    )


def output_arguments(output, record, accepted: np.ndarray, updates: int) -> tuple:
    """(pose (K, S, 3), degraded (K, S), compass accepted (K, C), output positions, record
    positions): the arrays the loop writes and the row of each grid sample and update in
    them (−1: not kept, ``filter.record_every``)."""
    pose, degraded = output.arrays()
    return (
        pose,
        degraded,
        accepted,
        _positions(output.pose, output.t.size),
        _positions(record, updates),
    )


def record_arguments(record) -> tuple[np.ndarray, ...]:
    """The per-update records the loop writes (``schemes.base.Record``)."""
    return (
        record.pose_covariance,
        record.parameters,
        record.parameter_std,
        record.nis,
        record.nis_dof,
    )


def _positions(kept, size: int) -> np.ndarray:
    """(size,) the row of each grid index in the kept arrays of a ``DecimatedTrack`` or a
    ``Record`` (−1: dropped); every index for a full track or record."""
    decimation = getattr(kept, "decimation", None)
    if decimation is None or decimation.every == 1:
        return np.arange(size, dtype=np.int64)
    return np.ascontiguousarray(decimation.position, dtype=np.int64)


@functools.cache
def warm_up(loop: str) -> None:
    """Load (or compile: ≈ 30 s each on the 2-core machine, then cached on disk) the loop
    ``"indirect"`` (:func:`indirect_feedback_loop`), ``"direct"`` (:func:`direct_filter_loop`)
    or ``"prefilter"`` (:func:`direct_prefilter_loop`)
    once per process, outside any timed region, with the argument types the schemes pass."""
    k, t, f = 1, 2, np.zeros
    log = (f((k, t, 5)), np.ones((k, t, 3), dtype=np.bool_), np.ones(t), np.arange(1.0, t + 1.0))
    starts = np.array([0, t], dtype=np.int64)
    compass = (
        np.zeros(2, dtype=np.int64),
        np.zeros(0, dtype=np.int64),
        f(0),
        f((k, 0)),
        np.ones((k, 0), dtype=np.bool_),
    )
    limits = (
        np.zeros((0, 2), dtype=np.int64),
        f((0, 3)),
        np.zeros((0, 2), dtype=np.int64),
        f((0, 2)),
    )
    positions = np.arange(t, dtype=np.int64)
    records = (f((k, 1, 3, 3)), f((k, 1, 10)), f((k, 1, 10)), f((k, 1)), f((k, 1)))
    accepted = np.zeros((k, 0), dtype=np.bool_)
    if loop == "indirect":
        outputs = (
            f((k, t, 3)),
            np.zeros((k, t), dtype=np.bool_),
            accepted,
            positions,
            positions[:1],
        )
        indirect_feedback_loop(
            log,
            starts,
            compass,
            (f((k, 19)), np.eye(19)[None].copy(), f((k, 5)), f((k, 10)), f(k)),
            0.5,
            np.array([1e-3, 1e-3, 1e-3, 1e-8]),
            f(10),
            np.array([1e-8, 1e-6, 1e-6, 1.0]),
            np.array([1e-3, 1e-4, 1e-6, 1e-6]),
            np.array([1e-4, -1.0, 9.0, 14.0]),
            limits,
            outputs,
            records,
            0.5,
            False,
            False,
        )
    elif loop == "direct":
        outputs = (
            f((k, 1, 3)),
            np.zeros((k, 1), dtype=np.bool_),
            accepted,
            positions[:1],
            positions[:1],
        )
        direct_filter_loop(
            log,
            starts,
            compass,
            (f((k, 20)), np.eye(20)[None].copy(), f(k), f(k)),
            0.5,
            np.array([[0.0, 2.0]]),
            f((9, k, 1)),
            np.ones((3, k, 1), dtype=np.bool_),
            np.array([1.0, 1.0, 1e-8]),
            f(10),
            np.array([1e-8, 1e-6, 1e-6]),
            1e-3,
            1e-2,
            np.array([1e-4, -1.0, 15.0]),
            limits,
            outputs,
            records,
            0.5,
        )
    elif loop == "prefilter":
        outputs = (
            f((k, 1, 3)),
            np.zeros((k, 1), dtype=np.bool_),
            accepted,
            positions[:1],
            positions[:1],
        )
        direct_prefilter_loop(
            log,
            starts,
            compass,
            (f((k, 19)), np.eye(19)[None].copy(), np.full((k, 2), 0.5), f((k, 10))),
            0.5,
            np.array([[0.0, 2.0]]),
            f((9, k, 1)),
            np.ones((3, k, 1), dtype=np.bool_),
            np.ones(10),
            np.ones((2, k)),
            1e-2,
            np.array([1e-4, -1.0]),
            np.zeros(19, dtype=np.bool_),
            np.zeros((0, 2), dtype=np.int64),
            limits,
            outputs,
            records,
        )
    else:
        raise ValueError(f"unknown compiled loop {loop!r}; allowed: indirect, direct, prefilter")
