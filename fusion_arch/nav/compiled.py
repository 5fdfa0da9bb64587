"""Compiled (numba) block error model: Φ and Q_d of one navigation block, step by step.

The maths is that of :mod:`fusion_arch.nav.error_model` — the step Jacobians A_j, B_j, G_j of
:func:`~fusion_arch.nav.error_model.step_jacobians` (derived there and checked against central
finite differences in ``tests/nav``) and their block accumulation
:func:`~fusion_arch.nav.error_model.accumulate` (suffix products S_A, S_B backwards over the steps;
Q_d's blocks nn: Σ S_A G Σ Gᵀ S_Aᵀ + S_B Qp S_Bᵀ, np: Σ S_B Qp, pp: Σ Qp). Here each run's steps
are visited once, backwards, and A_j, B_j, G_j are formed in small scratch arrays and used at
once, instead of (K, J, 5, 15) arrays and a Python loop over the steps. The numpy route stays the
reference: both give the same Φ and Q_d to round-off (``tests/nav/test_compiled_error_model.py``,
1e-12 relative, every degraded mode).

Why compiled: at K = 1 the numpy route costs about a hundred small array calls per block
(≈ 18 % of an ``indirect_feedback`` update on ``waypoint_tour``, cProfile). Measured with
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
    INS_ACCELEROMETER,
    INS_ENCODERS,
    SPEED_INS,
)
from fusion_arch.nav.parameters import (
    B_ACC_X,
    B_ACC_Y,
    B_GYRO,
    S_ACC_X,
    S_ACC_Y,
    S_GYRO,
    S_LEFT,
    S_RIGHT,
    S_TRACK,
)

__all__ = ["block_transition", "warm_up"]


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
def _step(
    before: np.ndarray,
    speed: float,
    dt: float,
    turn: float,
    heading_source: int,
    speed_source: int,
    ins_source: int,
    encoder_speed: float,
    encoder_rate: float,
    accel_x: float,
    accel_y: float,
    raw: np.ndarray,
    p: np.ndarray,
    track: float,
    a: np.ndarray,
    b: np.ndarray,
    g: np.ndarray,
    fq: np.ndarray,
) -> None:
    """A (5, 5), B (5, 10), G (5, 5) of one step into the scratch arrays (error_model's
    step_jacobians and IncrementChain.wrt_parameters / wrt_raw, one step of one run)."""
    theta = before[2]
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
    speed_theta = before[3] * -ins_s + before[4] * ins_c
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

    # chain rule through q(p, r): B = ∂f/∂q ∂q/∂p, G = ∂f/∂q ∂q/∂r
    encoder_left, encoder_right, gyro_integral, accel_x_integral, accel_y_integral = (
        raw[0],
        raw[1],
        raw[2],
        raw[3],
        raw[4],
    )
    b[:, :] = 0.0
    for i in range(5):
        f_speed, f_rate, f_gyro = fq[i, Q_SPEED], fq[i, Q_RATE], fq[i, Q_GYRO]
        f_ax, f_ay = fq[i, Q_ACC_X], fq[i, Q_ACC_Y]
        b[i, S_LEFT] = f_speed * (0.5 * encoder_left) - f_rate * (encoder_left / track)
        b[i, S_RIGHT] = f_speed * (0.5 * encoder_right) + f_rate * (encoder_right / track)
        b[i, S_TRACK] = -f_rate * (encoder_rate / (1.0 + p[S_TRACK]))
        b[i, S_GYRO] = f_gyro * gyro_integral
        b[i, B_GYRO] = f_gyro * dt
        b[i, S_ACC_X] = f_ax * accel_x_integral
        b[i, B_ACC_X] = f_ax * dt
        b[i, S_ACC_Y] = f_ay * accel_y_integral
        b[i, B_ACC_Y] = f_ay * dt
        g[i, 0] = (0.5 * f_speed - f_rate / track) * (1.0 + p[S_LEFT])
        g[i, 1] = (0.5 * f_speed + f_rate / track) * (1.0 + p[S_RIGHT])
        g[i, 2] = f_gyro * (1.0 + p[S_GYRO])
        g[i, 3] = f_ax * (1.0 + p[S_ACC_X])
        g[i, 4] = f_ay * (1.0 + p[S_ACC_Y])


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
    b = np.empty((5, n_p))
    g = np.empty((5, 5))
    fq = np.empty((5, 5))
    noise = np.empty((5, 5))
    s_a = np.empty((5, 5))
    s_b = np.empty((5, n_p))
    new_a = np.empty((5, 5))
    q_nn = np.empty((5, 5))
    q_np = np.empty((5, n_p))
    for k in range(runs):
        s_a[:, :] = 0.0
        for i in range(5):
            s_a[i, i] = 1.0
        s_b[:, :] = 0.0
        q_nn[:, :] = 0.0
        q_np[:, :] = 0.0
        for j in range(steps - 1, -1, -1):
            _step(
                before[k, j],
                speed[k, j],
                dt[j],
                turn[k, j],
                heading_source[k, j],
                speed_source[k, j],
                ins_source[k, j],
                encoder_speed[k, j],
                encoder_rate[k, j],
                accel_increment[k, j, 0],
                accel_increment[k, j, 1],
                raw[k, j],
                parameters[k],
                track[k],
                a,
                b,
                g,
                fq,
            )
            # noise of step j enters after it: S_A (suffix of the steps after j) G_j Σ_j^½
            for i in range(5):
                for c in range(5):
                    acc = 0.0
                    for m in range(5):
                        acc += s_a[i, m] * g[m, c]
                    noise[i, c] = acc * sigma[j, c]
            for i in range(5):
                for c in range(5):
                    acc = 0.0
                    for m in range(5):
                        acc += noise[i, m] * noise[c, m]
                    for m in range(n_p):
                        acc += s_b[i, m] * walk[j, m] * s_b[c, m]
                    q_nn[i, c] += acc
                for m in range(n_p):
                    q_np[i, m] += s_b[i, m] * walk[j, m]
            # suffix products: S_B ← S_B + S_A B_j, S_A ← S_A A_j
            for i in range(5):
                for m in range(n_p):
                    acc = 0.0
                    for r in range(5):
                        acc += s_a[i, r] * b[r, m]
                    s_b[i, m] += acc
                for c in range(5):
                    acc = 0.0
                    for r in range(5):
                        acc += s_a[i, r] * a[r, c]
                    new_a[i, c] = acc
            s_a[:, :] = new_a
        for i in range(5):
            for c in range(5):
                phi[k, i, c] = s_a[i, c]
                q[k, i, c] = 0.5 * (q_nn[i, c] + q_nn[c, i])
            for m in range(n_p):
                phi[k, i, 5 + m] = s_b[i, m]
                q[k, i, 5 + m] = q_np[i, m]
                q[k, 5 + m, i] = q_np[i, m]
        for m in range(n_p):
            phi[k, 5 + m, 5 + m] = 1.0
            total = 0.0
            for j in range(steps):
                total += walk[j, m]
            q[k, 5 + m, 5 + m] = total
    return phi, q


@functools.cache
def warm_up() -> None:
    """Load (or compile) :func:`block_transition` once per process, outside any timed region."""
    k, j = 1, 1
    f = np.zeros
    block_transition(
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
        f((j, 5)),
        f((j, 10)),
    )
