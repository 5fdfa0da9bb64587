"""Compiled (numba) navigation and error model: the navigation equations over a block, Φ and
Q_d of the block, and the indirect filter's velocity and yaw-rate rows.

:func:`navigate` is :func:`~fusion_arch.nav.navigation.propagate` step by step (its numpy route,
cumulative sums over the block, is the reference: ``tests/nav/test_compiled_navigation.py``,
1e-12, every heading, speed and INS fallback).

The maths is that of :mod:`fusion_arch.nav.error_model` — the step Jacobians A_j, B_j, G_j of
:func:`~fusion_arch.nav.error_model.step_jacobians` (derived there and checked against central
finite differences in ``tests/nav``) and their block accumulation
:func:`~fusion_arch.nav.error_model.accumulate` (suffix products S_A, S_B backwards over the steps;
Q_d's blocks nn: Σ S_A G Σ Gᵀ S_Aᵀ + S_B Qp S_Bᵀ, np: Σ S_B Qp, pp: Σ Qp). Here each run's steps
are visited once, backwards, instead of (K, J, 5, 15) arrays and a Python loop over the steps. The
products follow the Jacobians' structure: A_j is the identity but for columns 2–4, and B_j, G_j
are never formed — both are ∂f/∂q times a sparse chain factor (∂q/∂p: 11 non-zeros; ∂q/∂r:
diagonal but for the two wheels), so M = S_A ∂f/∂q is formed once per step and S_A B_j, S_A G_j
come from M entry by entry; Q_nn is accumulated on its upper triangle. Against the dense
5×5 / 5×10 products this takes ≈ 0.4× the time (``block_transition`` alone, in one process). The
numpy route stays the reference: both give the same Φ and Q_d to round-off
(``tests/nav/test_compiled_error_model.py``, 1e-12 relative, every degraded mode).

The rows (:func:`velocity_rows`, :func:`angular_rate_rows`) are z and H of
:func:`~fusion_arch.nav.error_model.velocity_difference` and
:func:`~fusion_arch.nav.error_model.angular_rate_difference` with the "prediction"
linearisation the schemes use, one run at a time with scalars in place of (K, J) arrays; the
numpy functions stay the reference (checked against finite differences) and both give the same
rows to round-off (``tests/nav/test_compiled_rows.py``, 1e-12, every sensor dropout).

:func:`rate_model_rows` is the whole yaw-rate measurement of the indirect schemes,
:meth:`fusion_arch.models.error_state.YawRateDifference.measure` (its numpy route, the
reference: ``tests/nav/test_compiled_context_rows.py``): the speed and rate the context predicts,
the rows above, the count-phase columns and the row's noise variance.

:func:`velocity_model_rows` is likewise the whole velocity measurement,
:meth:`fusion_arch.models.error_state.VelocityDifference.measure`: the rows above turned into
along/across-heading rows, their noise variances and the innovation.

:func:`pose_advance` is the direct filter's step 3,
:func:`fusion_arch.nav.direct_model.propagate_pose` (its numpy route the reference,
``tests/nav/test_nav_direct_model.py``, whose finite-difference test checks the compiled F).

:func:`wheel_speed_rows`, :func:`gyro_rows` and :func:`accelerometer_rows` are the direct
filter's raw-reading rows (:mod:`fusion_arch.models.total_state`: ``WheelSpeedReadings``,
``GyroReading``, ``AccelerometerReadings``; their numpy ``measure(..., compiled=False)`` the
references, ``tests/models/test_models.py``).

:func:`count_phase_transition` appends the four encoder count phases to Φ and Q_d as
:meth:`fusion_arch.models.error_state.ErrorStateTransition.block` does (its numpy route, the
reference: ``tests/nav/test_compiled_context_rows.py``, equal to round-off).

Why compiled: at K = 1 the numpy routes cost hundreds of small array calls per update — the
block model ≈ 18 %, the velocity and yaw-rate rows ≈ 40 % of an ``indirect_feedback`` update on
``waypoint_tour`` (cProfile of the bench's K = 1 case). Measured with
``python -m fusion_arch.bench`` (ratios only).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from fusion_arch.jit import compiled
from fusion_arch.nav.arc import SERIES_LIMIT
from fusion_arch.nav.error_model import Q_ACC_X, Q_ACC_Y, Q_GYRO, Q_RATE, Q_SPEED
from fusion_arch.nav.navigation import (
    HEADING_ENCODERS,
    HEADING_GYRO,
    HEADING_NONE,
    INS_ACCELEROMETER,
    INS_ENCODERS,
    INS_NONE,
    SPEED_ENCODERS,
    SPEED_INS,
)
from fusion_arch.nav.parameters import (
    B_ACC_X,
    B_ACC_Y,
    B_GYRO,
    N_PARAMETERS,
    S_ACC_X,
    S_ACC_Y,
    S_GYRO,
    S_LEFT,
    S_RIGHT,
    S_TRACK,
)

__all__ = [
    "accelerometer_rows",
    "angular_rate_rows",
    "block_transition",
    "compass_model_rows",
    "count_phase_transition",
    "direct_compass_rows",
    "direct_prediction",
    "error_state_transition",
    "gyro_rows",
    "heading_query",
    "heading_rows",
    "interval_integrals",
    "navigate",
    "pose_advance",
    "propagated_errors",
    "rate_model_rows",
    "se2_retract",
    "smoothed_gyro_rate",
    "velocity_model_rows",
    "velocity_rows",
    "warm_up",
    "wheel_speed_rows",
]


@compiled
def _sinc(u: float) -> float:
    if abs(u) < SERIES_LIMIT:
        u2 = u * u
        return 1.0 - u2 / 6.0 * (1.0 - u2 / 20.0 * (1.0 - u2 / 42.0 * (1.0 - u2 / 72.0)))
    return math.sin(u) / u


@compiled
def _sinc_derivative(u: float) -> float:
    if abs(u) < SERIES_LIMIT:
        u2 = u * u
        return u * (
            -1.0 / 3.0
            + u2 * (1.0 / 30.0 + u2 * (-1.0 / 840.0 + u2 * (1.0 / 45360.0 - u2 / 3991680.0)))
        )
    return (u * math.cos(u) - math.sin(u)) / (u * u)


@compiled
def _chain_row(
    f: np.ndarray,
    raw: np.ndarray,
    encoder_rate: float,
    dt: float,
    track: float,
    p: np.ndarray,
    out: np.ndarray,
    sign: float,
) -> None:
    """``out`` (10,) += sign · ∂z/∂p = ∂z/∂q · ∂q/∂p of one step (``IncrementChain.
    wrt_parameters``) for a partial ``f`` = ∂z/∂q (5,) and the step's raw readings ``raw`` =
    (r_L, r_R, G, ∫a_x, ∫a_y), corrected encoder rate, length [s] and track width [m]."""
    f_speed, f_rate, f_gyro, f_ax, f_ay = f[Q_SPEED], f[Q_RATE], f[Q_GYRO], f[Q_ACC_X], f[Q_ACC_Y]
    out[S_LEFT] += sign * (f_speed * (0.5 * raw[0]) - f_rate * (raw[0] / track))
    out[S_RIGHT] += sign * (f_speed * (0.5 * raw[1]) + f_rate * (raw[1] / track))
    out[S_TRACK] += sign * (-f_rate * (encoder_rate / (1.0 + p[S_TRACK])))
    out[S_GYRO] += sign * (f_gyro * raw[2])
    out[B_GYRO] += sign * (f_gyro * dt)
    out[S_ACC_X] += sign * (f_ax * raw[3])
    out[B_ACC_X] += sign * (f_ax * dt)
    out[S_ACC_Y] += sign * (f_ay * raw[4])
    out[B_ACC_Y] += sign * (f_ay * dt)


@compiled
def _step(
    theta: float,
    ins_vx: float,
    ins_vy: float,
    speed: float,
    dt: float,
    turn: float,
    heading_source: int,
    speed_source: int,
    ins_source: int,
    encoder_speed: float,
    accel_x: float,
    accel_y: float,
    a: np.ndarray,
    fq: np.ndarray,
) -> None:
    """A_j = ∂f/∂x (5, 5) and ∂f/∂q (5, 5) of one step of one run into the scratch arrays
    (error_model's step_jacobians). B_j = ∂f/∂q ∂q/∂p and G_j = ∂f/∂q ∂q/∂r
    (IncrementChain.wrt_parameters / wrt_raw) are not formed: :func:`block_transition` needs
    them only as S_A B_j and S_A G_j, which it takes as (S_A ∂f/∂q) ∂q/∂p and (S_A ∂f/∂q) ∂q/∂r
    with the sparse chain factors applied entry by entry."""
    a[:, :] = 0.0
    fq[:, :] = 0.0
    for i in range(5):
        a[i, i] = 1.0
    gyro_turn = 1.0 if heading_source == HEADING_GYRO else 0.0
    rate_turn = dt if heading_source == HEADING_ENCODERS else 0.0

    # position rows (nav.arc.arc_displacement_jacobian at distance speed·dt)
    from_ins = speed_source == SPEED_INS
    ins_c = math.cos(theta) if from_ins else 0.0
    ins_s = math.sin(theta) if from_ins else 0.0
    speed_theta = ins_vx * -ins_s + ins_vy * ins_c
    distance = speed * dt
    half = 0.5 * turn
    dir_c, dir_s = math.cos(theta + half), math.sin(theta + half)
    s = _sinc(half)
    sd = _sinc_derivative(half)
    d_dist_x, d_dist_y = s * dir_c, s * dir_s
    d_head_x, d_head_y = distance * s * -dir_s, distance * s * dir_c
    d_turn_x = distance * (0.5 * sd * dir_c + 0.5 * s * -dir_s)
    d_turn_y = distance * (0.5 * sd * dir_s + 0.5 * s * dir_c)
    d_speed_x, d_speed_y = d_dist_x * dt, d_dist_y * dt
    a[0, 2] += d_head_x + d_speed_x * speed_theta
    a[1, 2] += d_head_y + d_speed_y * speed_theta
    a[0, 3], a[0, 4] = d_speed_x * ins_c, d_speed_x * ins_s
    a[1, 3], a[1, 4] = d_speed_y * ins_c, d_speed_y * ins_s
    if not from_ins:
        fq[0, Q_SPEED], fq[1, Q_SPEED] = d_speed_x, d_speed_y
    fq[0, Q_GYRO], fq[1, Q_GYRO] = d_turn_x * gyro_turn, d_turn_y * gyro_turn
    fq[0, Q_RATE], fq[1, Q_RATE] = d_turn_x * rate_turn, d_turn_y * rate_turn
    fq[2, Q_GYRO] = gyro_turn
    fq[2, Q_RATE] = rate_turn

    # INS velocity rows: integrated (accelerometer), slaved to the encoders, or held
    c = s  # sinc(Δθ/2)
    phi_c, phi_s = dir_c, dir_s  # (cos, sin)(θ + Δθ/2)
    rot_x = phi_c * accel_x - phi_s * accel_y
    rot_y = phi_s * accel_x + phi_c * accel_y
    inc_x, inc_y = c * rot_x, c * rot_y
    after_c, after_s = math.cos(theta + turn), math.sin(theta + turn)
    slaved_x, slaved_y = encoder_speed * -after_s, encoder_speed * after_c
    accel_mode = ins_source == INS_ACCELEROMETER
    slaved_mode = ins_source == INS_ENCODERS
    if accel_mode:
        turn_vx = 0.5 * sd * rot_x + 0.5 * -inc_y
        turn_vy = 0.5 * sd * rot_y + 0.5 * inc_x
        a[3, 2], a[4, 2] = -inc_y, inc_x
        fq[3, Q_ACC_X], fq[4, Q_ACC_X] = c * phi_c, c * phi_s
        fq[3, Q_ACC_Y], fq[4, Q_ACC_Y] = c * -phi_s, c * phi_c
    elif slaved_mode:
        turn_vx, turn_vy = slaved_x, slaved_y
        a[3, 3], a[4, 4] = 0.0, 0.0
        a[3, 2], a[4, 2] = slaved_x, slaved_y
        fq[3, Q_SPEED], fq[4, Q_SPEED] = after_c, after_s
    else:
        turn_vx, turn_vy = 0.0, 0.0
    fq[3, Q_GYRO], fq[4, Q_GYRO] = turn_vx * gyro_turn, turn_vy * gyro_turn
    fq[3, Q_RATE], fq[4, Q_RATE] = turn_vx * rate_turn, turn_vy * rate_turn


@compiled
def block_transition(
    before: np.ndarray,
    speed: np.ndarray,
    dt: np.ndarray,
    turn: np.ndarray,
    heading_source: np.ndarray,
    speed_source: np.ndarray,
    ins_source: np.ndarray,
    encoder_speed: np.ndarray,
    encoder_rate: np.ndarray,
    accel_increment: np.ndarray,
    raw: np.ndarray,
    parameters: np.ndarray,
    track: np.ndarray,
    sigma: np.ndarray,
    walk: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """(Φ (K, 15, 15), Q_d (K, 15, 15)) of a block of J steps.

    ``before`` (K, J, 5) the navigation state before each step, ``speed`` (K, J) the speed the
    position used, ``dt`` (J,), ``turn`` (K, J) the heading increments, the source codes (K, J)
    int8, ``encoder_speed``, ``encoder_rate`` (K, J) and ``accel_increment`` (K, J, 2) the
    corrected increments, ``raw`` (K, J, 5) the raw integrals (r_L, r_R, G, ∫a_x, ∫a_y),
    ``parameters`` (K, 10), ``track`` (K,) [m], ``sigma`` (J, 5) the noise std of (n_L, n_R, n_G,
    n_ax, n_ay) per step and ``walk`` (J, 10) the parameter random-walk variances per step.
    """
    runs, steps = speed.shape
    n_p = parameters.shape[1]
    n = 5 + n_p
    phi = np.zeros((runs, n, n))
    q = np.zeros((runs, n, n))
    a = np.empty((5, 5))
    fq = np.empty((5, 5))
    m = np.empty((5, 5))
    noise = np.empty((5, 5))
    s_a = np.empty((5, 5))
    s_b = np.empty((5, n_p))
    s_b_walk = np.empty((5, n_p))
    q_nn = np.empty((5, 5))
    q_np = np.empty((5, n_p))
    for k in range(runs):
        p = parameters[k]
        wheel_left, wheel_right = 1.0 + p[S_LEFT], 1.0 + p[S_RIGHT]
        gyro_scale, accel_x_scale, accel_y_scale = (
            1.0 + p[S_GYRO],
            1.0 + p[S_ACC_X],
            1.0 + p[S_ACC_Y],
        )
        width = track[k]
        s_a[:, :] = 0.0
        for i in range(5):
            s_a[i, i] = 1.0
        s_b[:, :] = 0.0
        q_nn[:, :] = 0.0
        q_np[:, :] = 0.0
        for j in range(steps - 1, -1, -1):
            _step(
                before[k, j, 2],
                before[k, j, 3],
                before[k, j, 4],
                speed[k, j],
                dt[j],
                turn[k, j],
                heading_source[k, j],
                speed_source[k, j],
                ins_source[k, j],
                encoder_speed[k, j],
                accel_increment[k, j, 0],
                accel_increment[k, j, 1],
                a,
                fq,
            )
            # M = S_A ∂f/∂q over ∂f/∂q's structural non-zeros (speed: rows 0, 1, 3, 4;
            # rate, gyro: all rows; accelerometer: rows 3, 4), S_A the suffix after step j
            for i in range(5):
                s0, s1, s2, s3, s4 = s_a[i, 0], s_a[i, 1], s_a[i, 2], s_a[i, 3], s_a[i, 4]
                m[i, Q_SPEED] = (
                    s0 * fq[0, Q_SPEED]
                    + s1 * fq[1, Q_SPEED]
                    + s3 * fq[3, Q_SPEED]
                    + s4 * fq[4, Q_SPEED]
                )
                for col in (Q_RATE, Q_GYRO):
                    m[i, col] = (
                        s0 * fq[0, col]
                        + s1 * fq[1, col]
                        + s2 * fq[2, col]
                        + s3 * fq[3, col]
                        + s4 * fq[4, col]
                    )
                for col in (Q_ACC_X, Q_ACC_Y):
                    m[i, col] = s3 * fq[3, col] + s4 * fq[4, col]
                # noise of step j enters after it: S_A G_j Σ_j^½ = M ∂q/∂r Σ_j^½
                noise[i, 0] = (
                    (0.5 * m[i, Q_SPEED] - m[i, Q_RATE] / width) * wheel_left * sigma[j, 0]
                )
                noise[i, 1] = (
                    (0.5 * m[i, Q_SPEED] + m[i, Q_RATE] / width) * wheel_right * sigma[j, 1]
                )
                noise[i, 2] = m[i, Q_GYRO] * gyro_scale * sigma[j, 2]
                noise[i, 3] = m[i, Q_ACC_X] * accel_x_scale * sigma[j, 3]
                noise[i, 4] = m[i, Q_ACC_Y] * accel_y_scale * sigma[j, 4]
                for col in range(n_p):
                    s_b_walk[i, col] = s_b[i, col] * walk[j, col]
                    q_np[i, col] += s_b_walk[i, col]
            # Q_nn += S_A G Σ Gᵀ S_Aᵀ + S_B Qp S_Bᵀ (upper triangle; mirrored at the end)
            for i in range(5):
                for c in range(i, 5):
                    acc = 0.0
                    for col in range(5):
                        acc += noise[i, col] * noise[c, col]
                    for col in range(n_p):
                        acc += s_b_walk[i, col] * s_b[c, col]
                    q_nn[i, c] += acc
            # suffix products: S_B ← S_B + M ∂q/∂p (= S_A B_j), S_A ← S_A A_j (A_j = I but for
            # column 2, rows 0, 1, 3, 4, and columns 3, 4 of rows 0, 1, 3, 4)
            raw_left, raw_right = raw[k, j, 0], raw[k, j, 1]
            half_left, half_right = 0.5 * raw_left, 0.5 * raw_right
            turn_left, turn_right = raw_left / width, raw_right / width
            turn_track = encoder_rate[k, j] / (1.0 + p[S_TRACK])
            gyro_raw, accel_x_raw, accel_y_raw, step = (
                raw[k, j, 2],
                raw[k, j, 3],
                raw[k, j, 4],
                dt[j],
            )
            for i in range(5):
                m_v, m_r, m_g = m[i, Q_SPEED], m[i, Q_RATE], m[i, Q_GYRO]
                m_ax, m_ay = m[i, Q_ACC_X], m[i, Q_ACC_Y]
                s_b[i, S_LEFT] += m_v * half_left - m_r * turn_left
                s_b[i, S_RIGHT] += m_v * half_right + m_r * turn_right
                s_b[i, S_TRACK] += -m_r * turn_track
                s_b[i, S_GYRO] += m_g * gyro_raw
                s_b[i, B_GYRO] += m_g * step
                s_b[i, S_ACC_X] += m_ax * accel_x_raw
                s_b[i, B_ACC_X] += m_ax * step
                s_b[i, S_ACC_Y] += m_ay * accel_y_raw
                s_b[i, B_ACC_Y] += m_ay * step
                s0, s1, s2, s3, s4 = s_a[i, 0], s_a[i, 1], s_a[i, 2], s_a[i, 3], s_a[i, 4]
                s_a[i, 2] = s0 * a[0, 2] + s1 * a[1, 2] + s2 + s3 * a[3, 2] + s4 * a[4, 2]
                s_a[i, 3] = s0 * a[0, 3] + s1 * a[1, 3] + s3 * a[3, 3]
                s_a[i, 4] = s0 * a[0, 4] + s1 * a[1, 4] + s4 * a[4, 4]
        for i in range(5):
            for c in range(5):
                phi[k, i, c] = s_a[i, c]
                q[k, i, c] = q_nn[min(i, c), max(i, c)]
            for col in range(n_p):
                phi[k, i, 5 + col] = s_b[i, col]
                q[k, i, 5 + col] = q_np[i, col]
                q[k, 5 + col, i] = q_np[i, col]
        for col in range(n_p):
            phi[k, 5 + col, 5 + col] = 1.0
            total = 0.0
            for j in range(steps):
                total += walk[j, col]
            q[k, 5 + col, 5 + col] = total
    return phi, q


@compiled
def propagated_errors(
    before: np.ndarray,
    speed: np.ndarray,
    dt: np.ndarray,
    turn: np.ndarray,
    heading_source: np.ndarray,
    speed_source: np.ndarray,
    ins_source: np.ndarray,
    encoder_speed: np.ndarray,
    encoder_rate: np.ndarray,
    accel_increment: np.ndarray,
    raw: np.ndarray,
    parameters: np.ndarray,
    track: np.ndarray,
    nav_error: np.ndarray,
    drift: np.ndarray,
) -> np.ndarray:
    """(K, J, 3) the pose part of δ_j = A_j δ_{j−1} + B_j δp over a block's steps from
    δ_0 = ``nav_error`` (K, 5) with the parameter error ``drift`` (K, 10) held: the feed-forward
    output's propagated error (``schemes.indirect_feedforward._propagated_pose_errors``, whose
    numpy route through ``error_model.step_jacobians`` is the reference,
    ``tests/nav/test_compiled_error_model.py``). The trajectory arguments are
    :func:`block_transition`'s; A_j and ∂f/∂q come from the same step Jacobian, and
    B_j δp = ∂f/∂q (∂q/∂p δp) with the chain factor applied to δp as a 5-vector."""
    runs, steps = speed.shape
    out = np.empty((runs, steps, 3))
    a = np.empty((5, 5))
    fq = np.empty((5, 5))
    error = np.empty(5)
    moved = np.empty(5)
    dq = np.empty(5)
    for k in range(runs):
        p, d = parameters[k], drift[k]
        width = track[k]
        for i in range(5):
            error[i] = nav_error[k, i]
        for j in range(steps):
            _step(
                before[k, j, 2],
                before[k, j, 3],
                before[k, j, 4],
                speed[k, j],
                dt[j],
                turn[k, j],
                heading_source[k, j],
                speed_source[k, j],
                ins_source[k, j],
                encoder_speed[k, j],
                accel_increment[k, j, 0],
                accel_increment[k, j, 1],
                a,
                fq,
            )
            # ∂q/∂p δp (IncrementChain.wrt_parameters applied to δp)
            r = raw[k, j]
            dq[Q_SPEED] = 0.5 * r[0] * d[S_LEFT] + 0.5 * r[1] * d[S_RIGHT]
            dq[Q_RATE] = (
                -r[0] / width * d[S_LEFT]
                + r[1] / width * d[S_RIGHT]
                - encoder_rate[k, j] / (1.0 + p[S_TRACK]) * d[S_TRACK]
            )
            dq[Q_GYRO] = r[2] * d[S_GYRO] + dt[j] * d[B_GYRO]
            dq[Q_ACC_X] = r[3] * d[S_ACC_X] + dt[j] * d[B_ACC_X]
            dq[Q_ACC_Y] = r[4] * d[S_ACC_Y] + dt[j] * d[B_ACC_Y]
            for i in range(5):
                acc = 0.0
                for c in range(5):
                    acc += a[i, c] * error[c] + fq[i, c] * dq[c]
                moved[i] = acc
            for i in range(5):
                error[i] = moved[i]
            for i in range(3):
                out[k, j, i] = error[i]
    return out


# ---------------------------------------------------------------------------- measurement rows
@compiled
def _corrected(
    p: np.ndarray,
    nominal_track: float,
    encoder_left: float,
    encoder_right: float,
    gyro_integral: float,
    accel_x_integral: float,
    accel_y_integral: float,
    dt: float,
    encoders: bool,
    gyro: bool,
    accel: bool,
) -> tuple[float, float, float, float, float, int, float]:
    """One step of ``navigation.step_increments``: (v_enc, ω_enc, A_x, A_y, Δθ, heading source,
    track width), with its fallbacks (a missing sensor's quantities are 0)."""
    track = (1.0 + p[S_TRACK]) * nominal_track
    v_left = (1.0 + p[S_LEFT]) * encoder_left
    v_right = (1.0 + p[S_RIGHT]) * encoder_right
    speed = 0.5 * (v_left + v_right)
    rate = (v_right - v_left) / track
    gyro_turn = (1.0 + p[S_GYRO]) * gyro_integral + p[B_GYRO] * dt
    ax, ay = 0.0, 0.0
    if accel:
        ax = (1.0 + p[S_ACC_X]) * accel_x_integral + p[B_ACC_X] * dt
        ay = (1.0 + p[S_ACC_Y]) * accel_y_integral + p[B_ACC_Y] * dt
    if gyro:
        source, turn = HEADING_GYRO, gyro_turn
    elif encoders:
        source, turn = HEADING_ENCODERS, rate * dt
    else:
        source, turn = HEADING_NONE, 0.0
    if not encoders:
        speed, rate = 0.0, 0.0
    return speed, rate, ax, ay, turn, source, track


@compiled
def _half_step(
    theta: float, turn: float, ax: float, ay: float
) -> tuple[float, float, float, float, float, float, float, float, float]:
    """The velocity row's step terms at heading θ_J after a turn Δθ with the accelerometer
    increment A: (½ s₄ R(θ − Δθ/4) A (2), (cos, sin)(θ − Δθ/2), (cos, sin)(θ − Δθ/4), s₄ =
    sinc(Δθ/4), R(θ − Δθ/4) A (2)) — ``error_model._velocity_terms``."""
    c, s = math.cos(theta - 0.25 * turn), math.sin(theta - 0.25 * turn)
    s4 = _sinc(0.25 * turn)
    rot_x, rot_y = c * ax - s * ay, s * ax + c * ay
    mid_c, mid_s = math.cos(theta - 0.5 * turn), math.sin(theta - 0.5 * turn)
    return 0.5 * s4 * rot_x, 0.5 * s4 * rot_y, mid_c, mid_s, c, s, s4, rot_x, rot_y


@compiled
def velocity_rows(
    state: np.ndarray,
    parameters: np.ndarray,
    lin_state: np.ndarray,
    lin_parameters: np.ndarray,
    raw: np.ndarray,
    available: np.ndarray,
    dt: float,
    nominal_track: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(z (K, 2), H (K, 2, 15), valid (K, 2)) of ``error_model.velocity_difference`` with
    linearisation "prediction" at (``lin_state``, ``lin_parameters``).

    ``state`` (K, 5) and ``parameters`` (K, 10): the navigation point z is taken at; ``raw``
    (K, 5) the last step's (r_L, r_R, G, ∫a_x, ∫a_y), ``available`` (K, 3) its encoders, gyro
    and accelerometer, ``dt`` its length [s]. Per run: z from the measured readings; the wheel
    speeds the INS predicts at the linearisation point (``encoder_readings_from_ins``); H =
    −∂z/∂(s, p) at those (``_velocity_jacobian``, chain rule of ``IncrementChain``)."""
    runs = state.shape[0]
    z = np.zeros((runs, 2))
    h = np.zeros((runs, 2, 5 + N_PARAMETERS))
    valid = np.zeros((runs, 2), dtype=np.bool_)
    dq = np.empty((2, 5))
    predicted_raw = np.empty(5)
    for k in range(runs):
        enc, gyr, acc = available[k, 0], available[k, 1], available[k, 2]
        if not (enc and acc):
            continue
        valid[k, 0] = valid[k, 1] = True
        r = raw[k]
        # z at the navigation point, measured readings
        speed, _, ax, ay, turn, _, _ = _corrected(
            parameters[k], nominal_track, r[0], r[1], r[2], r[3], r[4], dt, enc, gyr, acc
        )
        half_x, half_y, mid_c, mid_s, _, _, _, _, _ = _half_step(state[k, 2], turn, ax, ay)
        z[k, 0] = state[k, 3] - half_x - speed * mid_c
        z[k, 1] = state[k, 4] - half_y - speed * mid_s
        # wheel speeds the INS predicts at the linearisation point
        lp = lin_parameters[k]
        _, _, ax, ay, turn, _, track = _corrected(
            lp, nominal_track, r[0], r[1], r[2], r[3], r[4], dt, enc, gyr, acc
        )
        theta = lin_state[k, 2]
        half_x, half_y, mid_c, mid_s, _, _, _, _, _ = _half_step(theta, turn, ax, ay)
        predicted = (lin_state[k, 3] - half_x) * mid_c + (lin_state[k, 4] - half_y) * mid_s
        half_difference = 0.5 * turn / dt * track
        left = (predicted - half_difference) / (1.0 + lp[S_LEFT])
        right = (predicted + half_difference) / (1.0 + lp[S_RIGHT])
        # H at the linearisation point with the predicted wheel speeds
        speed, rate, ax, ay, turn, source, track = _corrected(
            lp, nominal_track, left, right, r[2], r[3], r[4], dt, enc, gyr, acc
        )
        half_x, half_y, mid_c, mid_s, c, s, s4, rot_x, rot_y = _half_step(theta, turn, ax, ay)
        sd = _sinc_derivative(0.25 * turn)
        turn_x = -0.125 * sd * rot_x + 0.125 * s4 * -rot_y + 0.5 * speed * -mid_s
        turn_y = -0.125 * sd * rot_y + 0.125 * s4 * rot_x + 0.5 * speed * mid_c
        gyro_turn = 1.0 if source == HEADING_GYRO else 0.0
        rate_turn = dt if source == HEADING_ENCODERS else 0.0
        dq[:, :] = 0.0
        dq[0, Q_GYRO], dq[1, Q_GYRO] = turn_x * gyro_turn, turn_y * gyro_turn
        dq[0, Q_RATE], dq[1, Q_RATE] = turn_x * rate_turn, turn_y * rate_turn
        dq[0, Q_SPEED], dq[1, Q_SPEED] = -mid_c, -mid_s
        dq[0, Q_ACC_X], dq[1, Q_ACC_X] = -0.5 * s4 * c, -0.5 * s4 * s
        dq[0, Q_ACC_Y], dq[1, Q_ACC_Y] = -0.5 * s4 * -s, -0.5 * s4 * c
        # H = −∂z/∂(s, p): ∂z/∂v = I, ∂z/∂θ = −J (half + v u_mid)
        h[k, 0, 3] = h[k, 1, 4] = -1.0
        h[k, 0, 2] = -(half_y + speed * mid_s)
        h[k, 1, 2] = half_x + speed * mid_c
        predicted_raw[0], predicted_raw[1] = left, right
        predicted_raw[2], predicted_raw[3], predicted_raw[4] = r[2], r[3], r[4]
        for i in range(2):
            _chain_row(dq[i], predicted_raw, rate, dt, track, lp, h[k, i, 5:], -1.0)
    return z, h, valid


@compiled
def angular_rate_rows(
    parameters: np.ndarray,
    lin_parameters: np.ndarray,
    raw: np.ndarray,
    available: np.ndarray,
    dt: np.ndarray,
    speed: np.ndarray,
    rate: np.ndarray,
    nominal_track: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(z (K, 1), H (K, 1, 15), valid (K, 1)) of ``error_model.angular_rate_difference`` with
    linearisation "prediction" at ``lin_parameters`` and the readings
    ``error_model.predicted_rate_readings`` makes of ``speed`` (K, J) [m/s] and ``rate`` (K,)
    [rad/s].

    ``parameters`` (K, 10) those z is taken with; ``raw`` (K, J, 5) the block's (r_L, r_R, G,
    ∫a_x, ∫a_y), ``available`` (K, J, 3) its encoders, gyro and accelerometer, ``dt`` (J,) the
    step lengths [s]."""
    runs, steps = speed.shape
    z = np.zeros((runs, 1))
    h = np.zeros((runs, 1, 5 + N_PARAMETERS))
    valid = np.zeros((runs, 1), dtype=np.bool_)
    dq = np.zeros(5)
    predicted_raw = np.zeros(5)
    dz_dp = np.empty(N_PARAMETERS)
    for k in range(runs):
        p, lp = parameters[k], lin_parameters[k]
        lin_track = (1.0 + lp[S_TRACK]) * nominal_track
        half_difference = 0.5 * rate[k] * lin_track
        gyro_rate = (rate[k] - lp[B_GYRO]) / (1.0 + lp[S_GYRO])
        span, total = 0.0, 0.0
        dz_dp[:] = 0.0
        for j in range(steps):
            if not (available[k, j, 0] and available[k, j, 1]):
                continue
            step = dt[j]
            span += step
            # z: measured readings with the navigation's parameters (both sensors report)
            r = raw[k, j]
            _, w_enc, _, _, gyro_turn, _, _ = _corrected(
                p, nominal_track, r[0], r[1], r[2], r[3], r[4], step, True, True, False
            )
            total += w_enc * step - gyro_turn
            # ∂(ω_enc Δt − Δθ_g)/∂p at the predicted readings (wheels and gyro turning at ω̂)
            left = (speed[k, j] - half_difference) / (1.0 + lp[S_LEFT])
            right = (speed[k, j] + half_difference) / (1.0 + lp[S_RIGHT])
            predicted_rate = ((1.0 + lp[S_RIGHT]) * right - (1.0 + lp[S_LEFT]) * left) / lin_track
            predicted_raw[0], predicted_raw[1], predicted_raw[2] = left, right, gyro_rate * step
            dq[Q_RATE], dq[Q_GYRO] = step, -1.0
            _chain_row(dq, predicted_raw, predicted_rate, step, lin_track, lp, dz_dp, 1.0)
        if span > 0.0:
            valid[k, 0] = True
            z[k, 0] = total / span
            for i in range(N_PARAMETERS):
                h[k, 0, 5 + i] = -dz_dp[i] / span
    return z, h, valid


@compiled
def _still(left: np.ndarray, right: np.ndarray, available: np.ndarray) -> bool:
    """Every available wheel reading of the run's block is exactly zero, and it has one
    (``models.base.wheels_still``)."""
    any_available = False
    for j in range(left.shape[0]):
        if available[j, 0]:
            any_available = True
            if left[j] != 0.0 or right[j] != 0.0:
                return False
    return any_available


@compiled
def rate_model_rows(
    parameters: np.ndarray,
    lin_parameters: np.ndarray,
    raw: np.ndarray,
    available: np.ndarray,
    dt: np.ndarray,
    previous_states: np.ndarray,
    states: np.ndarray,
    heading_increment: np.ndarray,
    ins_source: np.ndarray,
    initial_state: np.ndarray,
    error: np.ndarray,
    previous_rate: np.ndarray,
    nominal_track: float,
    gyro_noise_density: float,
    tick_length: float,
    white_variance: float,
    still_white_variance: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(innovation (K, 1), H (K, 1, n), variance (K, 1), valid (K, 1)) of the indirect yaw-rate
    row (``YawRateDifference.measure``), n = 15 + 4 count phases.

    The predicted speed per step is the INS velocity, corrected by the prior error mean
    ``error`` (K, n), at the mid-step heading — the block-start INS speed on steps whose INS is
    not integrated — (``ErrorStateContext.predicted_speed_and_rate``), the rate the previous
    block's (``previous_rate`` (K,)); z and the 15 error columns are :func:`angular_rate_rows`';
    the count-phase columns (−(1+s_L), 1+s_R, 1+s_L, −(1+s_R))/(b ΔT) where the row spans the
    whole block (``count_phase.encoder_rate_columns``); the variance N_g²/ΔT, the ticks'
    2(ℓ²/6)/(b ΔT)² where they are not modelled by the phases, and the white wheel noise
    2 σ_w² mean(Δt)/(b² ΔT) at ``still_white_variance`` where the block stands still. The
    innovation is z − H δ̂⁻; invalid rows are zero."""
    runs, steps = heading_increment.shape
    n = error.shape[1]
    speed = np.empty((runs, steps))
    for k in range(runs):
        start = initial_state[k]
        start_speed = (start[3] + error[k, 3]) * math.cos(start[2]) + (
            start[4] + error[k, 4]
        ) * math.sin(start[2])
        for j in range(steps):
            if ins_source[k, j] == INS_ACCELEROMETER:
                mid = previous_states[k, j, 2] + 0.5 * heading_increment[k, j]
                vx = 0.5 * (previous_states[k, j, 3] + states[k, j, 3]) + error[k, 3]
                vy = 0.5 * (previous_states[k, j, 4] + states[k, j, 4]) + error[k, 4]
                speed[k, j] = vx * math.cos(mid) + vy * math.sin(mid)
            else:
                speed[k, j] = start_speed
    z, h, valid = angular_rate_rows(
        parameters, lin_parameters, raw, available, dt, speed, previous_rate, nominal_track
    )
    span = 0.0
    for j in range(steps):
        span += dt[j]
    mean_dt = span / steps
    innovation = np.zeros((runs, 1))
    jacobian = np.zeros((runs, 1, n))
    variance = np.empty((runs, 1))
    for k in range(runs):
        lp = lin_parameters[k]
        track = (1.0 + lp[S_TRACK]) * nominal_track
        whole = True
        for j in range(steps):
            if not (available[k, j, 0] and available[k, j, 1]):
                whole = False
        still = _still(raw[k, :, 0], raw[k, :, 1], available[k])
        white = still_white_variance if still else white_variance
        ticks = 0.0 if whole else 2.0 * tick_length**2 / 6.0 / (track * span) ** 2
        variance[k, 0] = (
            gyro_noise_density**2 / span + ticks + 2.0 * white * mean_dt / (track**2 * span)
        )
        if not valid[k, 0]:
            continue
        row = jacobian[k, 0]
        for i in range(15):
            row[i] = h[k, 0, i]
        if whole:
            per = 1.0 / (track * span)
            row[15] = -(1.0 + lp[S_LEFT]) * per
            row[16] = (1.0 + lp[S_RIGHT]) * per
            row[17] = (1.0 + lp[S_LEFT]) * per
            row[18] = -(1.0 + lp[S_RIGHT]) * per
        predicted = 0.0
        for i in range(n):
            predicted += row[i] * error[k, i]
        innovation[k, 0] = z[k, 0] - predicted
    return innovation, jacobian, variance, valid


@compiled
def velocity_model_rows(
    state: np.ndarray,
    parameters: np.ndarray,
    lin_state: np.ndarray,
    lin_parameters: np.ndarray,
    raw: np.ndarray,
    available: np.ndarray,
    dt: np.ndarray,
    nominal_track: float,
    error: np.ndarray,
    tick_variance: float,
    white_variance: float,
    still_white_variance: float,
    across_variance_ratio: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(innovation (K, 2), H (K, 2, n), variance (K, 2), valid (K, 2)) of the indirect velocity
    rows (``VelocityDifference.measure``), n = 15 + 4 count phases (zero columns here).

    z and H of the block's last step by :func:`velocity_rows` (``raw`` (K, J, 5), ``available``
    (K, J, 3), ``dt`` (J,) of the whole block), turned by Rᵀ(θ_f) into along/across-heading
    rows; variances ½ σ² and ½ ρ σ² with the per-sample wheel-speed variance σ² =
    ``tick_variance`` + the white part, at ``still_white_variance`` where the block stands still
    (``models.base.speed_sample_variance``); the innovation is z − H δ̂⁻ (``error`` (K, n)),
    invalid rows are zero."""
    runs, steps = raw.shape[0], raw.shape[1]
    n = error.shape[1]
    last = steps - 1
    z, h, valid = velocity_rows(
        state,
        parameters,
        lin_state,
        lin_parameters,
        np.ascontiguousarray(raw[:, last]),
        np.ascontiguousarray(available[:, last]),
        dt[last],
        nominal_track,
    )
    innovation = np.zeros((runs, 2))
    jacobian = np.zeros((runs, 2, n))
    variance = np.empty((runs, 2))
    for k in range(runs):
        still = _still(raw[k, :, 0], raw[k, :, 1], available[k])
        along = 0.5 * (tick_variance + (still_white_variance if still else white_variance))
        variance[k, 0], variance[k, 1] = along, along * across_variance_ratio
        c, s = math.cos(state[k, 2]), math.sin(state[k, 2])
        for row in range(2):
            if not valid[k, row]:
                continue
            a, b = (c, s) if row == 0 else (-s, c)
            difference = a * z[k, 0] + b * z[k, 1]
            predicted = 0.0
            for i in range(15):
                value = a * h[k, 0, i] + b * h[k, 1, i]
                jacobian[k, row, i] = value
                predicted += value * error[k, i]
            innovation[k, row] = difference - predicted
    return innovation, jacobian, variance, valid


@compiled
def pose_advance(state: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(state with the pose moved along the interval's arc (K, 16), F (K, 16, 16)) of the direct
    model (``direct_model.propagate_pose``): distance v Δt and turn ω Δt from the state's
    interval means (columns 3, 4), the position by the arc's chord, the heading wrapped; F is
    the identity but for ∂(x, y)/∂(θ, v, ω) and ∂θ/∂ω = Δt."""
    runs, n = state.shape
    new = state.copy()
    f = np.zeros((runs, n, n))
    for k in range(runs):
        for i in range(n):
            f[k, i, i] = 1.0
        theta, v, omega = state[k, 2], state[k, 3], state[k, 4]
        distance, turn = v * dt, omega * dt
        half = 0.5 * turn
        c, s = math.cos(theta + half), math.sin(theta + half)
        sinc_half = _sinc(half)
        factor = distance * sinc_half
        new[k, 0] += factor * c
        new[k, 1] += factor * s
        new[k, 2] = _wrap(theta + turn)
        half_derivative, half_sinc = 0.5 * _sinc_derivative(half), 0.5 * sinc_half
        # ∂/∂θ: factor · J u; ∂/∂v: sinc · u · Δt; ∂/∂ω: distance (½ sinc′ u + ½ sinc J u) Δt
        f[k, 0, 2], f[k, 1, 2] = factor * -s, factor * c
        f[k, 0, 3], f[k, 1, 3] = sinc_half * c * dt, sinc_half * s * dt
        f[k, 0, 4] = distance * (half_derivative * c + half_sinc * -s) * dt
        f[k, 1, 4] = distance * (half_derivative * s + half_sinc * c) * dt
        f[k, 2, 4] = dt
    return new, f


@compiled
def heading_rows(
    final_heading: np.ndarray,
    heading_increment: np.ndarray,
    heading_source: np.ndarray,
    encoder_rate: np.ndarray,
    raw: np.ndarray,
    dt: np.ndarray,
    parameters: np.ndarray,
    track: np.ndarray,
    weights: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """(θ(t_c) (K, C), ∂θ(t_c)/∂p (K, C, 10)) of ``ErrorStateContext.heading_at``: the heading
    at instants inside the block, θ(t_c) = θ_f − Σ_l w[c, l] Δθ_l, and its parameter columns
    −Σ_l w[c, l] ∂Δθ_l/∂p (``IncrementChain.turn_wrt_parameters``: the gyro's scale and bias on
    gyro steps, the wheels' scales and track on encoder-heading steps).

    ``heading_increment``, ``heading_source``, ``encoder_rate`` (K, J) the navigation's step
    increments, ``raw`` (K, J, 5) the steps' (r_L, r_R, G, ∫a_x, ∫a_y), ``dt`` (J,) [s],
    ``parameters`` (K, 10), ``track`` (K,) [m], ``weights`` (C, J)."""
    runs, steps = heading_increment.shape
    count = weights.shape[0]
    heading = np.empty((runs, count))
    d_parameters = np.zeros((runs, count, N_PARAMETERS))
    turn_p = np.empty(N_PARAMETERS)
    dq = np.zeros(5)
    for k in range(runs):
        p = parameters[k]
        for c in range(count):
            heading[k, c] = final_heading[k]
        for j in range(steps):
            # ∂Δθ_j/∂q: the gyro increment, Δt·ω_enc in the encoder fallback, 0 when held
            source = heading_source[k, j]
            dq[Q_GYRO] = 1.0 if source == HEADING_GYRO else 0.0
            dq[Q_RATE] = dt[j] if source == HEADING_ENCODERS else 0.0
            turn_p[:] = 0.0
            _chain_row(dq, raw[k, j], encoder_rate[k, j], dt[j], track[k], p, turn_p, 1.0)
            for c in range(count):
                w = weights[c, j]
                if w == 0.0:
                    continue
                heading[k, c] -= w * heading_increment[k, j]
                for i in range(N_PARAMETERS):
                    d_parameters[k, c, i] -= w * turn_p[i]
    return heading, d_parameters


@compiled
def heading_query(
    final_heading: np.ndarray,
    heading_increment: np.ndarray,
    heading_source: np.ndarray,
    encoder_rate: np.ndarray,
    raw: np.ndarray,
    dt: np.ndarray,
    time: np.ndarray,
    parameters: np.ndarray,
    track: np.ndarray,
    times: np.ndarray,
    state_size: int,
) -> tuple[np.ndarray, np.ndarray, bool]:
    """(θ(t_c) (K, C), ∂δθ(t_c)/∂δ (K, C, ``state_size``), every instant inside the block) of
    ``ErrorStateContext.heading_at`` for the instants ``times`` (C,) [s] of a block of step end
    times ``time`` (J,): each instant's step i (the first with τ_i ≥ t) and fraction
    α = (t − τ_{i−1})/Δt_i give the weights w_l = 1 (l > i), 1 − α (l = i), 0 (l < i)
    (``error_state._step_weights``) for :func:`heading_rows`; the Jacobian is e_θ plus its
    parameter columns (5 … 14). Instants outside (τ_0 − Δt_0, τ_J] make the flag False."""
    steps, count = time.shape[0], times.shape[0]
    weights = np.zeros((count, steps))
    inside = True
    for c in range(count):
        step = 0
        while step < steps and time[step] < times[c]:
            step += 1
        if step >= steps or times[c] <= time[0] - dt[0]:
            inside = False
            continue
        alpha = (times[c] - (time[step] - dt[step])) / dt[step]
        weights[c, step] = 1.0 - alpha
        for j in range(step + 1, steps):
            weights[c, j] = 1.0
    heading, d_parameters = heading_rows(
        final_heading,
        heading_increment,
        heading_source,
        encoder_rate,
        raw,
        dt,
        parameters,
        track,
        weights,
    )
    runs = heading.shape[0]
    jacobian = np.zeros((runs, count, state_size))
    for k in range(runs):
        for c in range(count):
            jacobian[k, c, 2] = 1.0
            for i in range(N_PARAMETERS):
                jacobian[k, c, 5 + i] = d_parameters[k, c, i]
    return heading, jacobian, inside


@compiled
def compass_model_rows(
    final_heading: np.ndarray,
    heading_increment: np.ndarray,
    heading_source: np.ndarray,
    encoder_rate: np.ndarray,
    raw: np.ndarray,
    dt: np.ndarray,
    time: np.ndarray,
    parameters: np.ndarray,
    track: np.ndarray,
    times: np.ndarray,
    error: np.ndarray,
    compass_heading: np.ndarray,
    available: np.ndarray,
    bias_index: int,
    bias_column: int,
    variance: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]:
    """(innovation, H, variance, valid (K, C), every instant inside the block) of
    ``models.compass.CompassHeading.measure`` on an ``ErrorStateContext`` (its generic route
    the reference): θ̂(t_c) and ∂δθ(t_c)/∂δ by :func:`heading_query`, H = ∂δθ/∂δ − e_{b_c}
    (``bias_index`` the parameter's index among the parameters, ``bias_column`` its error-state
    column), y = wrap(ψ_raw + b̂_c − θ̂(t_c)) −
    H δ̂⁻ (``error`` δ̂⁻ (K, n)); rows of unavailable samples zero and invalid."""
    heading, jacobian, inside = heading_query(
        final_heading,
        heading_increment,
        heading_source,
        encoder_rate,
        raw,
        dt,
        time,
        parameters,
        track,
        times,
        error.shape[1],
    )
    runs, count = heading.shape
    n = error.shape[1]
    column = bias_column
    innovation = np.zeros((runs, count))
    variances = np.full((runs, count), variance)
    for k in range(runs):
        bias = parameters[k, bias_index]
        for c in range(count):
            jacobian[k, c, column] -= 1.0
            if not available[k, c]:
                jacobian[k, c, :] = 0.0
                continue
            predicted = 0.0
            for i in range(n):
                predicted += jacobian[k, c, i] * error[k, i]
            innovation[k, c] = _wrap(compass_heading[k, c] + bias - heading[k, c]) - predicted
    return innovation, jacobian, variances, available.copy(), inside


# ------------------------------------------------------------------- direct-model rows
#: first parameter column of the direct state (``direct_model._OFFSET``) and its count phases
_DIRECT_PARAMETERS, _DIRECT_PHASES = 6, 16


@compiled
def direct_compass_rows(
    state: np.ndarray,
    start_time: float,
    times: np.ndarray,
    compass_heading: np.ndarray,
    available: np.ndarray,
    bias_column: int,
    variance: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(innovation, H, variance, valid) (K, C) of ``models.compass.CompassHeading.measure`` on a
    ``DirectContext`` (its generic route the reference): θ(t_c) = θ_s + ω·(t_c − t_s) along the
    interval's arc, H = e_θ + (t_c − t_s)·e_ω − e_{b_c}, y = wrap(ψ_raw + b̂_c − θ(t_c)) (a total
    state is linearised at its own mean: no H δ term); rows of unavailable samples zero and
    invalid. Columns θ = 2, ω = 4 of the direct state (``direct_model``)."""
    runs, n = state.shape
    count = times.shape[0]
    innovation = np.zeros((runs, count))
    jacobian = np.zeros((runs, count, n))
    variances = np.full((runs, count), variance)
    for k in range(runs):
        for c in range(count):
            if not available[k, c]:
                continue
            offset = times[c] - start_time
            jacobian[k, c, 2] = 1.0
            jacobian[k, c, 4] = offset
            jacobian[k, c, bias_column] -= 1.0
            heading = state[k, 2] + state[k, 4] * offset
            innovation[k, c] = _wrap(compass_heading[k, c] + state[k, bias_column] - heading)
    return innovation, jacobian, variances, available.copy()


@compiled
def wheel_speed_rows(
    state: np.ndarray,
    nominal_track: float,
    linearisation_rate: np.ndarray,
    linearisation_speed: np.ndarray,
    linearised: bool,
    coverage: np.ndarray,
    duration: float,
    observed_left: np.ndarray,
    observed_right: np.ndarray,
    available: np.ndarray,
    sample_factor: np.ndarray,
    block_left: np.ndarray,
    block_right: np.ndarray,
    block_available: np.ndarray,
    tick_variance: float,
    white_variance: float,
    still_white_variance: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(innovation (K, 2), H (K, 2, 20), variance (K, 2), valid (K, 2)) of the raw interval-mean
    wheel speeds (``WheelSpeedReadings.measure``): h = (v ∓ ω b/2)/(1 + s) − (ε_e − ε_s)/ΔT
    (``direct_model.encoder_measurement``) with the calibration columns at the low-passed
    ``linearisation_rate``/``_speed`` where ``linearised``, the phase columns ±1/ΔT where the
    encoders cover the interval, the per-sample variance (the white part at its standstill
    figure where every wheel reading of ``block_left``/``block_right`` (K, J) is zero) times
    ``sample_factor``."""
    runs = state.shape[0]
    n = state.shape[1]
    innovation = np.zeros((runs, 2))
    jacobian = np.zeros((runs, 2, n))
    variance = np.empty((runs, 2))
    valid = np.zeros((runs, 2), dtype=np.bool_)
    track_column = _DIRECT_PARAMETERS + S_TRACK
    for k in range(runs):
        x = state[k]
        v, w = x[3], x[4]
        half = 0.5 * (1.0 + x[track_column]) * nominal_track
        per_second = 1.0 / duration if coverage[k] >= 1.0 - 1e-9 else 0.0
        still = _still(block_left[k], block_right[k], block_available[k])
        per_sample = tick_variance + (still_white_variance if still else white_variance)
        for row in range(2):
            sign = -1.0 if row == 0 else 1.0
            column = _DIRECT_PARAMETERS + (S_LEFT if row == 0 else S_RIGHT)
            one = 1.0 + x[column]
            h = (v + sign * w * half) / one
            variance[k, row] = per_sample * sample_factor[k]
            if not available[k]:
                continue
            valid[k, row] = True
            jac = jacobian[k, row]
            jac[3] = 1.0 / one
            jac[4] = sign * half / one
            jac[track_column] = sign * w * 0.5 * nominal_track / one
            jac[column] = -h / one
            if linearised:
                rate, speed = linearisation_rate[k], linearisation_speed[k]
                lin_half = (1.0 + x[track_column]) * (0.5 * nominal_track)
                jac[track_column] = sign * rate * (0.5 * nominal_track) / one
                jac[column] = -(speed + sign * rate * lin_half) / one**2
            start, end = _DIRECT_PHASES + row, _DIRECT_PHASES + 2 + row
            jac[start] = per_second
            jac[end] = -per_second
            h = h - per_second * (x[end] - x[start])
            observed = observed_left[k] if row == 0 else observed_right[k]
            innovation[k, row] = observed - h
    return innovation, jacobian, variance, valid


@compiled
def gyro_rows(
    state: np.ndarray,
    rate: np.ndarray,
    coverage: np.ndarray,
    duration: float,
    available: np.ndarray,
    noise_density: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(innovation (K, 1), H (K, 1, n), variance (K, 1), valid (K, 1)) of the raw interval-mean
    gyro rate Ω = (ω − b_g)/(1 + s_g) (``GyroReading.measure``), R = N_g²/T_covered."""
    runs, n = state.shape
    innovation = np.zeros((runs, 1))
    jacobian = np.zeros((runs, 1, n))
    variance = np.empty((runs, 1))
    valid = np.zeros((runs, 1), dtype=np.bool_)
    bias, scale = _DIRECT_PARAMETERS + B_GYRO, _DIRECT_PARAMETERS + S_GYRO
    for k in range(runs):
        x = state[k]
        variance[k, 0] = noise_density**2 / max(coverage[k] * duration, 1e-300)
        if not available[k]:
            continue
        one = 1.0 + x[scale]
        h = (x[4] - x[bias]) / one
        valid[k, 0] = True
        jacobian[k, 0, 4] = 1.0 / one
        jacobian[k, 0, bias] = -1.0 / one
        jacobian[k, 0, scale] = -h / one
        innovation[k, 0] = rate[k] - h
    return innovation, jacobian, variance, valid


@compiled
def accelerometer_rows(
    state: np.ndarray,
    accel_x: np.ndarray,
    accel_y: np.ndarray,
    coverage: np.ndarray,
    duration: float,
    available: np.ndarray,
    noise_density: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(innovation (K, 2), H (K, 2, n), variance (K, 2), valid (K, 2)) of the raw interval-mean
    accelerations (a − b_ax)/(1 + s_ax), (v ω − b_ay)/(1 + s_ay)
    (``AccelerometerReadings.measure``), R = N_a²/T_covered on both."""
    runs, n = state.shape
    innovation = np.zeros((runs, 2))
    jacobian = np.zeros((runs, 2, n))
    variance = np.empty((runs, 2))
    valid = np.zeros((runs, 2), dtype=np.bool_)
    bias_x, scale_x = _DIRECT_PARAMETERS + B_ACC_X, _DIRECT_PARAMETERS + S_ACC_X
    bias_y, scale_y = _DIRECT_PARAMETERS + B_ACC_Y, _DIRECT_PARAMETERS + S_ACC_Y
    for k in range(runs):
        x = state[k]
        value = noise_density**2 / max(coverage[k] * duration, 1e-300)
        variance[k, 0], variance[k, 1] = value, value
        if not available[k]:
            continue
        v, w = x[3], x[4]
        one_x, one_y = 1.0 + x[scale_x], 1.0 + x[scale_y]
        hx = (x[5] - x[bias_x]) / one_x
        hy = (v * w - x[bias_y]) / one_y
        valid[k, 0], valid[k, 1] = True, True
        jacobian[k, 0, 5] = 1.0 / one_x
        jacobian[k, 0, bias_x] = -1.0 / one_x
        jacobian[k, 0, scale_x] = -hx / one_x
        jacobian[k, 1, 3] = w / one_y
        jacobian[k, 1, 4] = v / one_y
        jacobian[k, 1, bias_y] = -1.0 / one_y
        jacobian[k, 1, scale_y] = -hy / one_y
        innovation[k, 0] = accel_x[k] - hx
        innovation[k, 1] = accel_y[k] - hy
    return innovation, jacobian, variance, valid


# ---------------------------------------------------------------------------- navigation
@compiled
def _wrap(angle: float) -> float:
    """``angles.wrap_angle`` of one angle: (−π, π]."""
    wrapped = (angle + math.pi) % (2.0 * math.pi) - math.pi
    return math.pi if wrapped == -math.pi else wrapped


@compiled
def navigate(
    state: np.ndarray,
    raw: np.ndarray,
    available: np.ndarray,
    dt: np.ndarray,
    parameters: np.ndarray,
    nominal_track: float,
) -> tuple[
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
]:
    """``navigation.propagate`` of a block, step by step: (states (K, J, 5), speed (K, J), and
    the ``StepIncrements`` fields encoder_speed, encoder_rate, gyro_increment, accel_increment
    (K, J, 2), heading_increment, track_width (K,), heading_source, speed_source, ins_source).

    ``state`` (K, 5) before the block, ``raw`` (K, J, 5) the steps' (r_L, r_R, G, ∫a_x, ∫a_y),
    ``available`` (K, J, 3) their encoders, gyro and accelerometer, ``dt`` (J,) [s]."""
    runs, steps = raw.shape[0], raw.shape[1]
    states = np.empty((runs, steps, 5))
    speed_used = np.empty((runs, steps))
    encoder_speed = np.empty((runs, steps))
    encoder_rate = np.empty((runs, steps))
    gyro_increment = np.empty((runs, steps))
    accel_increment = np.empty((runs, steps, 2))
    heading_increment = np.empty((runs, steps))
    track_width = np.empty(runs)
    heading_source = np.empty((runs, steps), dtype=np.int8)
    speed_source = np.empty((runs, steps), dtype=np.int8)
    ins_source = np.empty((runs, steps), dtype=np.int8)
    for k in range(runs):
        p = parameters[k]
        x, y, theta, vx, vy = state[k, 0], state[k, 1], state[k, 2], state[k, 3], state[k, 4]
        for j in range(steps):
            enc, gyr, acc = available[k, j, 0], available[k, j, 1], available[k, j, 2]
            r = raw[k, j]
            step = dt[j]
            v_enc, w_enc, ax, ay, turn, source, track = _corrected(
                p, nominal_track, r[0], r[1], r[2], r[3], r[4], step, enc, gyr, acc
            )
            track_width[k] = track
            encoder_speed[k, j], encoder_rate[k, j] = v_enc, w_enc
            gyro_increment[k, j] = turn if gyr else 0.0
            accel_increment[k, j, 0], accel_increment[k, j, 1] = ax, ay
            heading_increment[k, j] = turn
            heading_source[k, j] = source
            speed_source[k, j] = SPEED_ENCODERS if enc else SPEED_INS
            if acc:
                ins = INS_ACCELEROMETER
            elif enc:
                ins = INS_ENCODERS
            else:
                ins = INS_NONE
            ins_source[k, j] = ins
            # position along the arc, with the speed of the encoders or the INS before the step
            speed = v_enc if enc else vx * math.cos(theta) + vy * math.sin(theta)
            speed_used[k, j] = speed
            half = 0.5 * turn
            factor = speed * step * _sinc(half)
            x += factor * math.cos(theta + half)
            y += factor * math.sin(theta + half)
            # INS velocity: integrated, slaved to the encoders, or held
            if ins == INS_ACCELEROMETER:
                c, s = math.cos(theta + half), math.sin(theta + half)
                sinc_half = _sinc(half)
                vx += sinc_half * (c * ax - s * ay)
                vy += sinc_half * (s * ax + c * ay)
            elif ins == INS_ENCODERS:
                vx = v_enc * math.cos(theta + turn)
                vy = v_enc * math.sin(theta + turn)
            theta += turn
            states[k, j, 0], states[k, j, 1], states[k, j, 2] = x, y, _wrap(theta)
            states[k, j, 3], states[k, j, 4] = vx, vy
        if steps == 0:
            track_width[k] = (1.0 + p[S_TRACK]) * nominal_track
    return (
        states,
        speed_used,
        encoder_speed,
        encoder_rate,
        gyro_increment,
        accel_increment,
        heading_increment,
        track_width,
        heading_source,
        speed_source,
        ins_source,
    )


@compiled
def count_phase_transition(
    phi_core: np.ndarray,
    q_core: np.ndarray,
    encoder_left: np.ndarray,
    encoder_right: np.ndarray,
    encoder_available: np.ndarray,
    dt: np.ndarray,
    parameters: np.ndarray,
    heading: np.ndarray,
    phase_variance: float,
    couple_position: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """(Φ (K, n + 4, n + 4), Q_d) of the core ``phi_core``, ``q_core`` (K, n, n) with the count
    phases (ε_s,L, ε_s,R, ε_e,L, ε_e,R) appended (``models.count_phase``): ε_s ← ε_e; ε_e kept
    by a wheel whose raw distance over the block (``encoder_left``/``encoder_right`` (K, J)
    [rad/s] where ``encoder_available``, times ``dt`` (J,)) is zero, else fresh with variance
    ``phase_variance`` [m²]. ``couple_position`` (the indirect error state, δ = true − nav):
    the block's distance error ½ (1 + s_w)(ε_e,w − ε_s,w) along the final ``heading`` (K,) in
    the two position rows, with ``parameters`` (K, 10) the wheel scales; else no coupling
    (``count_phase.with_count_phases``, the direct schemes: the phases enter their
    measurements only)."""
    runs, n = phi_core.shape[0], phi_core.shape[1]
    size = n + 4
    phi = np.zeros((runs, size, size))
    q = np.zeros((runs, size, size))
    g = np.zeros((4, 2))  # the noise input's non-zero rows: x, y, ε_e,L, ε_e,R
    scales = np.empty(2)
    counting = np.empty(2)
    for k in range(runs):
        left, right = 0.0, 0.0
        for j in range(dt.shape[0]):
            if encoder_available[k, j]:
                left += encoder_left[k, j] * dt[j]
                right += encoder_right[k, j] * dt[j]
        counting[0] = 1.0 if left != 0.0 else 0.0
        counting[1] = 1.0 if right != 0.0 else 0.0
        scales[0], scales[1] = 1.0 + parameters[k, S_LEFT], 1.0 + parameters[k, S_RIGHT]
        direction = (math.cos(heading[k]), math.sin(heading[k]))  # used only when coupled
        for i in range(n):
            for c in range(n):
                phi[k, i, c] = phi_core[k, i, c]
                q[k, i, c] = q_core[k, i, c]
        for w in range(2):
            start, end = n + w, n + 2 + w
            phi[k, start, end] = 1.0
            phi[k, end, end] = 1.0 - counting[w]
            for i in range(2):
                c_end = 0.5 * direction[i] * scales[w] if couple_position else 0.0
                phi[k, i, end] = -c_end * counting[w]
                g[i, w] = c_end * counting[w]
            g[2 + w, w] = counting[w]
            g[3 - w, w] = 0.0
        rows = (0, 1, n + 2, n + 3)
        for a in range(4):
            for b in range(4):
                q[k, rows[a], rows[b]] += phase_variance * (g[a, 0] * g[b, 0] + g[a, 1] * g[b, 1])
    return phi, q


@compiled
def error_state_transition(
    before: np.ndarray,
    speed: np.ndarray,
    dt: np.ndarray,
    turn: np.ndarray,
    heading_source: np.ndarray,
    speed_source: np.ndarray,
    ins_source: np.ndarray,
    encoder_speed: np.ndarray,
    encoder_rate: np.ndarray,
    accel_increment: np.ndarray,
    raw: np.ndarray,
    parameters: np.ndarray,
    track: np.ndarray,
    encoder_speed_std: float,
    gyro_noise_density: float,
    accel_noise_density: float,
    parameter_random_walk: np.ndarray,
    encoder_left: np.ndarray,
    encoder_right: np.ndarray,
    encoder_available: np.ndarray,
    final_heading: np.ndarray,
    phase_variance: float,
) -> tuple[np.ndarray, np.ndarray]:
    """(Φ, Q_d) (K, 19, 19) of ``models.error_state.ErrorStateTransition.block`` in one call:
    the step noise of ``nav.error_model.ErrorStateNoise.step_variances`` (σ_enc per wheel,
    N_g²Δt, N_a²Δt, q_p²Δt), :func:`block_transition` and the count phases of
    :func:`count_phase_transition` coupled to the position (the indirect error state); the
    route through those pieces separately is its reference."""
    steps = dt.shape[0]
    n_p = parameter_random_walk.shape[0]
    sigma = np.empty((steps, 5))
    walk = np.empty((steps, n_p))
    for j in range(steps):
        sigma[j, 0] = math.sqrt(encoder_speed_std**2)
        sigma[j, 1] = sigma[j, 0]
        sigma[j, 2] = math.sqrt(gyro_noise_density**2 * dt[j])
        sigma[j, 3] = math.sqrt(accel_noise_density**2 * dt[j])
        sigma[j, 4] = sigma[j, 3]
        for i in range(n_p):
            walk[j, i] = parameter_random_walk[i] ** 2 * dt[j]
    phi, q = block_transition(
        before,
        speed,
        dt,
        turn,
        heading_source,
        speed_source,
        ins_source,
        encoder_speed,
        encoder_rate,
        accel_increment,
        raw,
        parameters,
        track,
        sigma,
        walk,
    )
    return count_phase_transition(
        phi,
        q,
        encoder_left,
        encoder_right,
        encoder_available,
        dt,
        parameters,
        final_heading,
        phase_variance,
        True,
    )


@compiled
def direct_prediction(
    state: np.ndarray,
    duration: float,
    jerk_density: float,
    angular_acceleration_density: float,
    parameter_random_walk: np.ndarray,
    encoder_left: np.ndarray,
    encoder_right: np.ndarray,
    encoder_available: np.ndarray,
    dt: np.ndarray,
    phase_variance: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x⁻ (K, 20), F (K, 20, 20), Q (K, 20, 20)) of ``schemes.direct_filter.predicted_interval``
    (its numpy route the reference): the direct model's velocity step over ``duration`` [s]
    (``nav.direct_model.predict_velocities``: v += a·Δ, F = I + Δ e_v e_aᵀ, Q of
    ``DirectProcessNoise.covariance``) with the count phases appended uncoupled
    (:func:`count_phase_transition`), and x⁻ = F x with the core part moved as above. Columns
    v = 3, a = 5, ω = 4, parameters 6 … 15 of the direct state."""
    runs, size = state.shape
    core = size - 4
    f_core = np.zeros((runs, core, core))
    q_core = np.zeros((runs, core, core))
    qj = jerk_density**2
    for k in range(runs):
        for i in range(core):
            f_core[k, i, i] = 1.0
        f_core[k, 3, 5] = duration
        q_core[k, 3, 3] = qj * duration**3 / 3.0
        q_core[k, 3, 5] = qj * duration**2 / 2.0
        q_core[k, 5, 3] = q_core[k, 3, 5]
        q_core[k, 5, 5] = qj * duration
        q_core[k, 4, 4] = angular_acceleration_density**2 * duration
        for i in range(parameter_random_walk.shape[0]):
            q_core[k, 6 + i, 6 + i] = parameter_random_walk[i] ** 2 * duration
    f, q = count_phase_transition(
        f_core,
        q_core,
        encoder_left,
        encoder_right,
        encoder_available,
        dt,
        np.zeros((runs, parameter_random_walk.shape[0])),
        np.zeros(runs),
        phase_variance,
        False,
    )
    x = np.empty((runs, size))
    for k in range(runs):
        for i in range(size):
            total = 0.0
            for j in range(size):
                total += f[k, i, j] * state[k, j]
            x[k, i] = total
        for i in range(core):
            x[k, i] = state[k, i]
        x[k, 3] += state[k, 5] * duration
    return x, f, q


@compiled
def se2_retract(state: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """(K, 5) ``schemes.invariant_ekf.retract`` (its numpy route the reference): exp(ζ) X̂ for
    the navigation part of ζ — position and velocity rotated by φ = ζ_θ plus V(φ) times their
    ζ parts, V the SE(2) left Jacobian [[a, −b], [b, a]] with a = sin φ/φ, b = (1 − cos φ)/φ
    (1 − φ²/6 and φ/2 for |φ| < 1e-6), heading θ + φ wrapped."""
    runs = state.shape[0]
    out = np.empty((runs, 5))
    for k in range(runs):
        phi = zeta[k, 2]
        if abs(phi) < 1e-6:
            a, b = 1.0 - phi**2 / 6.0, phi / 2.0
        else:
            a, b = math.sin(phi) / phi, (1.0 - math.cos(phi)) / phi
        c, s = math.cos(phi), math.sin(phi)
        for first in (0, 3):
            x, y = state[k, first], state[k, first + 1]
            zx, zy = zeta[k, first], zeta[k, first + 1]
            out[k, first] = (c * x - s * y) + (a * zx + -b * zy)
            out[k, first + 1] = (s * x + c * y) + (b * zx + a * zy)
        out[k, 2] = _wrap(state[k, 2] + phi)
    return out


@compiled
def smoothed_gyro_rate(
    available: np.ndarray,
    dt: np.ndarray,
    gyro_increment: np.ndarray,
    previous: np.ndarray,
    keep: float,
) -> np.ndarray:
    """(K,) [rad/s] ``schemes.indirect._smoothed_gyro_rate`` (its numpy route the reference):
    the block's corrected gyro rate Σ Δθ_g / Σ Δt over the steps with a gyro reading
    (``previous`` where there is none), low-passed, keep·previous + (1 − keep)·rate."""
    runs, steps = gyro_increment.shape
    out = np.empty(runs)
    for k in range(runs):
        span = 0.0
        turned = 0.0
        for j in range(steps):
            if available[k, j, 1]:
                span += dt[j]
                turned += gyro_increment[k, j]
        rate = turned / span if span > 0.0 else previous[k]
        out[k] = keep * previous[k] + (1.0 - keep) * rate
    return out


@compiled
def interval_integrals(
    start: np.ndarray,
    end: np.ndarray,
    values: np.ndarray,
    valid: np.ndarray,
    t_start: np.ndarray,
    t_end: np.ndarray,
    tolerance: float,
) -> tuple[np.ndarray, np.ndarray]:
    """(integral (K, J, d), available (K, J)) of an interval stream over the nav steps
    (t_start_j, t_end_j]: ``nav.preintegration._integrate``'s numpy route (its reference,
    ``tests/nav/test_nav_preintegration.py``, and both equal brute force) in one merge pass.

    ``start``, ``end`` (N,) the samples' ascending, non-overlapping intervals, ``values``
    (K, N, d) (0 where invalid), ``valid`` (K, N), ``t_start``, ``t_end`` (J,) ascending. The
    integral is Σ_i values_i · |(start_i, end_i] ∩ (t_start, t_end]| summed directly (not as a
    difference of cumulative sums, which loses digits over a long log); a step is available
    where the samples cover it to within ``tolerance`` [s] and none overlapping it by more
    than ``tolerance`` is invalid."""
    runs, n, d = values.shape
    steps = t_end.shape[0]
    integral = np.zeros((runs, steps, d))
    available = np.zeros((runs, steps), dtype=np.bool_)
    invalid = np.zeros((runs, n + 1), dtype=np.int64)
    for k in range(runs):
        for i in range(n):
            invalid[k, i + 1] = invalid[k, i] + (0 if valid[k, i] else 1)
    after_start = 0  # first sample ending after t_start
    first = 0  # first sample ending after t_start + tolerance
    stop = 0  # first sample starting at or after t_end − tolerance
    for j in range(steps):
        a, b = t_start[j], t_end[j]
        while after_start < n and end[after_start] <= a:
            after_start += 1
        while first < n and end[first] <= a + tolerance:
            first += 1
        while stop < n and start[stop] < b - tolerance:
            stop += 1
        covered = 0.0
        i = after_start
        while i < n and start[i] < b:
            overlap = min(end[i], b) - max(start[i], a)
            if overlap > 0.0:
                covered += overlap
                for k in range(runs):
                    for c in range(d):
                        integral[k, j, c] += values[k, i, c] * overlap
            i += 1
        full = covered >= (b - a) - tolerance
        last = max(stop, first)
        for k in range(runs):
            available[k, j] = full and invalid[k, last] == invalid[k, first]
            if not available[k, j]:
                for c in range(d):
                    integral[k, j, c] = 0.0
    return integral, available


@functools.cache
def warm_up() -> None:
    """Load (or compile) the kernels the schemes call once per process, outside any timed
    region (the row kernels the model kernels call inside are compiled with them)."""
    k, j = 1, 1
    f = np.zeros
    smoothed_gyro_rate(np.ones((k, j, 3), dtype=np.bool_), np.ones(j), f((k, j)), f(k), 0.5)
    interval_integrals(
        f(j), np.ones(j), f((k, j, 2)), np.ones((k, j), dtype=np.bool_), f(j), np.ones(j), 1e-9
    )
    # the trajectory's arguments of block_transition (error_model.transition_arguments' layout)
    trajectory = (
        f((k, j, 5)),
        f((k, j)),
        np.ones(j),
        f((k, j)),
        f((k, j), dtype=np.int8),
        f((k, j), dtype=np.int8),
        f((k, j), dtype=np.int8),
        f((k, j)),
        f((k, j)),
        f((k, j, 2)),
        f((k, j, 5)),
        f((k, 10)),
        np.ones(k),
    )
    block_transition(*trajectory, f((j, 5)), f((j, 10)))
    propagated_errors(*trajectory, f((k, 5)), f((k, 10)))
    error_state_transition(
        *trajectory,
        1e-3,
        1e-3,
        1e-3,
        f(10),
        f((k, j)),
        f((k, j)),
        np.ones((k, j), dtype=np.bool_),
        f(k),
        1e-8,
    )
    direct_prediction(
        f((k, 20)),
        0.1,
        1e-2,
        1e-2,
        f(10),
        f((k, j)),
        f((k, j)),
        np.ones((k, j), dtype=np.bool_),
        np.ones(j),
        1e-8,
    )
    se2_retract(f((k, 5)), f((k, 19)))
    ones = np.ones((k, 10))
    navigate(f((k, 5)), f((k, j, 5)), f((k, j, 3)) == 0, np.ones(j), f((k, 10)), 0.5)
    b = np.ones((k, j, 3), dtype=np.bool_)
    count_phase_transition(
        f((k, 15, 15)),
        f((k, 15, 15)),
        f((k, j)),
        f((k, j)),
        b[..., 0],
        np.ones(j),
        ones,
        f(k),
        1e-8,
        True,
    )
    pose_advance(f((k, 16)), 0.1)
    rate_model_rows(
        ones,
        ones,
        f((k, j, 5)),
        b,
        np.ones(j),
        f((k, j, 5)),
        f((k, j, 5)),
        f((k, j)),
        f((k, j), dtype=np.int8),
        f((k, 5)),
        f((k, 19)),
        f(k),
        0.5,
        1e-3,
        1e-4,
        1e-4,
        1e-8,
    )
    velocity_model_rows(
        f((k, 5)),
        ones,
        f((k, 5)),
        ones,
        f((k, j, 5)),
        b,
        np.ones(j),
        0.5,
        f((k, 19)),
        1e-8,
        1e-4,
        1e-8,
        1.0,
    )
    state, one_run = f((k, 20)), np.ones(k)
    wheel_speed_rows(
        state,
        0.5,
        f(k),
        f(k),
        True,
        one_run,
        0.1,
        f(k),
        f(k),
        one_run > 0,
        one_run,
        f((k, j)),
        f((k, j)),
        b,
        1e-8,
        1e-4,
        1e-8,
    )
    gyro_rows(state, f(k), one_run, 0.1, one_run > 0, 1e-3)
    direct_compass_rows(
        state, 0.0, np.ones(1), f((k, 1)), np.ones((k, 1), dtype=np.bool_), 15, 1e-4
    )
    accelerometer_rows(state, f(k), f(k), one_run, 0.1, one_run > 0, 1e-2)
    # the block's arguments of heading_query (ErrorStateContext._heading_arguments' layout)
    heading_block = (
        f(k),
        f((k, j)),
        f((k, j), dtype=np.int8),
        f((k, j)),
        f((k, j, 5)),
        np.ones(j),
        np.ones(j),
        f((k, 10)),
        np.ones(k),
    )
    heading_query(*heading_block, np.ones(1), 19)
    compass_model_rows(
        *heading_block,
        np.ones(1),
        f((k, 19)),
        f((k, 1)),
        np.ones((k, 1), dtype=np.bool_),
        9,
        14,
        1e-4,
    )
