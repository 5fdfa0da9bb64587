"""Navigation equations (docs/architecture.md §5), batched over K runs, at sensor rate on the nav grid.

Navigation state (K, 5), world frame: ``(x, y, θ, v_ins_x, v_ins_y)`` — position [m], heading
[rad] wrapped to (−π, π], and the INS velocity [m/s] obtained by integrating the accelerometers.

Per nav step j (length Δt, raw integrals from :class:`~fusion_arch.nav.preintegration.NavInputs`)
with parameters p, corrected = (1 + s)·raw + b (docs/architecture.md §3):

* encoders: v_L = (1 + s_L)·r_L, v_R = (1 + s_R)·r_R, b = (1 + s_D)·b_nom,
  v_enc = (v_L + v_R)/2, ω_enc = (v_R − v_L)/b (CCW positive; the paper writes
  ω = (V_L − V_R)/L, the opposite sign);
* gyro: Δθ_g = (1 + s_g)·G + b_g·Δt with G = ∫ raw gyro dt over the step;
* accelerometers: A = ((1 + s_ax)·∫a_x + b_ax·Δt, (1 + s_ay)·∫a_y + b_ay·Δt) (body frame);
* heading: θ_j = θ_{j−1} + Δθ with Δθ = Δθ_g; if the gyro is unavailable Δθ = ω_enc·Δt
  (:attr:`HeadingSource.ENCODERS`), if the encoders are unavailable too Δθ = 0 (held);
* position: the exact constant-curvature arc of distance v·Δt and turn Δθ (:mod:`.arc`), where
  v = v_enc, or, when the encoders are unavailable, the INS velocity along the heading,
  v = v_ins(τ_{j−1})·(cos θ_{j−1}, sin θ_{j−1}) (:attr:`SpeedSource.INS`);
* INS velocity: v_ins_j = v_ins_{j−1} + sinc(Δθ/2)·R(θ_{j−1} + Δθ/2)·A, the exact integral of a
  body acceleration constant over the step while the heading turns uniformly (R(θ_mid)·A to first
  order); when the accelerometer is unavailable the INS velocity is slaved to the encoders,
  v_ins_j = v_enc·(cos θ_j, sin θ_j), or held if the encoders are unavailable as well.

With true parameters and exact interval-mean readings of a motion with constant speed and turn rate
over each step (straight line, arc, turn in place; also constant acceleration in a straight line)
these equations reproduce the motion exactly.

:func:`propagate` runs a block of steps with constant parameters vectorised over the block (the
heading, INS velocity and position are cumulative sums; fallbacks are resolved in closed form);
:func:`nav_step` is the same equation for one step, written sequentially (used for Jacobians).
References: Nasir & Roth 2012 §2 (encoder/gyro/accelerometer kinematics); Borenstein & Feng 1996.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.jit import contiguous
from fusion_arch.nav import parameters as P
from fusion_arch.nav.arc import arc_displacement, rotate, sinc, unit
from fusion_arch.nav.preintegration import NavInputs

#: Column order of a navigation state (K, 5).
NAV_STATE_NAMES: tuple[str, ...] = ("x", "y", "theta", "v_ins_x", "v_ins_y")
X, Y, THETA, VX, VY = range(5)
N_NAV_STATES = 5


class HeadingSource(IntEnum):
    """Where a step's heading increment comes from."""

    GYRO = 0
    ENCODERS = 1  #: gyro unavailable: Δθ = ω_enc·Δt (degraded)
    NONE = 2  #: gyro and encoders unavailable: heading held (degraded)


class SpeedSource(IntEnum):
    """Where a step's travelled distance comes from."""

    ENCODERS = 0
    INS = 1  #: encoders unavailable: INS velocity along the heading (degraded)


class InsSource(IntEnum):
    """How a step advances the INS velocity."""

    ACCELEROMETER = 0
    ENCODERS = 1  #: accelerometer unavailable: slaved to the encoder velocity (degraded)
    NONE = 2  #: accelerometer and encoders unavailable: held (degraded)


#: the source codes as plain ints for the per-step hot paths (IntEnum member lookup costs a
#: Python-level ``__getattr__`` on Python 3.11, about a microsecond, dozens of times per update)
HEADING_GYRO, HEADING_ENCODERS, HEADING_NONE = (int(s) for s in HeadingSource)
SPEED_ENCODERS, SPEED_INS = (int(s) for s in SpeedSource)
INS_ACCELEROMETER, INS_ENCODERS, INS_NONE = (int(s) for s in InsSource)


@dataclass(frozen=True)
class StepIncrements:
    """State-independent per-step quantities (K, J) for one parameter vector per run.

    ``encoder_speed`` v_enc [m/s], ``encoder_rate`` ω_enc [rad/s], ``gyro_increment`` Δθ_g [rad],
    ``accel_increment`` (K, J, 2) corrected body ∫a dt [m/s], ``heading_increment`` Δθ actually
    used [rad], ``track_width`` b (K,) [m], and the source codes of each step.
    """

    encoder_speed: np.ndarray
    encoder_rate: np.ndarray
    gyro_increment: np.ndarray
    accel_increment: np.ndarray
    heading_increment: np.ndarray
    track_width: np.ndarray
    heading_source: np.ndarray
    speed_source: np.ndarray
    ins_source: np.ndarray


@dataclass(frozen=True)
class NavTrajectory:
    """Result of :func:`propagate` over one block of J steps.

    ``states`` (K, J, 5) after every step; ``initial_state`` (K, 5) before the block;
    ``increments`` the per-step corrected quantities; ``speed`` (K, J) the speed used for the
    position (v_enc or the INS fallback); ``inputs`` the block's :class:`NavInputs`.
    """

    inputs: NavInputs
    parameters: np.ndarray
    initial_state: np.ndarray
    states: np.ndarray
    increments: StepIncrements
    speed: np.ndarray
    #: (K, J, 5) the block's raw integrals (:meth:`NavInputs.raw_integrals`), formed once by
    #: :func:`propagate` for every kernel that reads them (navigation, block transition, rows)
    raw: np.ndarray

    @property
    def final_state(self) -> np.ndarray:
        """(K, 5) state at the end of the block (the filter update time)."""
        return self.states[:, -1]

    @property
    def previous_states(self) -> np.ndarray:
        """(K, J, 5) state before each step."""
        return np.concatenate([self.initial_state[:, None], self.states[:, :-1]], axis=1)

    @property
    def degraded(self) -> np.ndarray:
        """(K, J) bool: some fallback was used on that step."""
        inc = self.increments
        return (inc.heading_source != 0) | (inc.speed_source != 0) | (inc.ins_source != 0)


def check_state(state: np.ndarray, runs: int) -> np.ndarray:
    """Return ``state`` as float64 (K, 5), raising ValueError if the shape is wrong."""
    s = np.asarray(state, dtype=np.float64)
    if s.shape != (runs, N_NAV_STATES):
        raise ValueError(
            f"navigation state must have shape ({runs}, {N_NAV_STATES}) with columns "
            f"{NAV_STATE_NAMES}, got {s.shape}"
        )
    return s


def initial_state(pose: np.ndarray, runs: int, velocity: np.ndarray | None = None) -> np.ndarray:
    """(K, 5) navigation state from a pose (3,) or (K, 3) and an optional world velocity."""
    out = np.zeros((runs, N_NAV_STATES))
    out[:, :3] = np.broadcast_to(np.asarray(pose, dtype=np.float64), (runs, 3))
    out[:, THETA] = wrap_angle(out[:, THETA])
    if velocity is not None:
        out[:, VX:] = np.broadcast_to(np.asarray(velocity, dtype=np.float64), (runs, 2))
    return out


def step_increments(
    inputs: NavInputs, parameters: np.ndarray, nominal_track_width_m: float | None = None
) -> StepIncrements:
    """Corrected per-step quantities of ``inputs`` with ``parameters`` (K, 10)."""
    p = P.check_parameters(parameters, inputs.runs)
    b_nom = inputs.nominal_track_width_m if nominal_track_width_m is None else nominal_track_width_m
    columns = p.T[:, :, None]  # (10, K, 1): one column per parameter
    dt = inputs.dt
    v_left = (1.0 + columns[P.S_LEFT]) * inputs.encoder_left
    v_right = (1.0 + columns[P.S_RIGHT]) * inputs.encoder_right
    track = (1.0 + p[:, P.S_TRACK]) * float(b_nom)
    encoder_speed = 0.5 * (v_left + v_right)
    encoder_rate = (v_right - v_left) / track[:, None]
    gyro = (1.0 + columns[P.S_GYRO]) * inputs.gyro_integral + columns[P.B_GYRO] * dt
    enc, gyr, acc = inputs.encoder_available, inputs.gyro_available, inputs.accel_available
    accel = np.empty((*acc.shape, 2))
    accel[..., 0] = (1.0 + columns[P.S_ACC_X]) * inputs.accel_x_integral + columns[P.B_ACC_X] * dt
    accel[..., 1] = (1.0 + columns[P.S_ACC_Y]) * inputs.accel_y_integral + columns[P.B_ACC_Y] * dt
    if not acc.all():
        accel[~acc] = 0.0
    all_encoders = enc.all()
    heading_source = np.where(
        gyr, HEADING_GYRO, np.where(enc, HEADING_ENCODERS, HEADING_NONE)
    ).astype(np.int8)
    if gyr.all():
        heading = gyro
    else:
        heading = np.where(gyr, gyro, np.where(enc, encoder_rate * dt, 0.0))
    return StepIncrements(
        encoder_speed=encoder_speed if all_encoders else np.where(enc, encoder_speed, 0.0),
        encoder_rate=encoder_rate if all_encoders else np.where(enc, encoder_rate, 0.0),
        gyro_increment=gyro if gyr.all() else np.where(gyr, gyro, 0.0),
        accel_increment=accel,
        heading_increment=heading,
        track_width=track,
        heading_source=heading_source,
        speed_source=np.where(enc, SPEED_ENCODERS, SPEED_INS).astype(np.int8),
        ins_source=np.where(acc, INS_ACCELEROMETER, np.where(enc, INS_ENCODERS, INS_NONE)).astype(
            np.int8
        ),
    )


def _advance(
    state: np.ndarray, inc: StepIncrements, j: int, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """One step of the navigation equations from state (K, 5); returns (new state, speed)."""
    theta = state[:, THETA]
    turn = inc.heading_increment[:, j]
    from_ins = inc.speed_source[:, j] == SPEED_INS
    speed = np.where(
        from_ins,
        state[:, VX] * np.cos(theta) + state[:, VY] * np.sin(theta),
        inc.encoder_speed[:, j],
    )
    new = np.empty_like(state)
    new[:, :2] = state[:, :2] + arc_displacement(speed * dt, theta, turn)
    new_theta = theta + turn
    new[:, THETA] = wrap_angle(new_theta)
    ins = inc.ins_source[:, j]
    integrated = state[:, VX:] + sinc(0.5 * turn)[:, None] * rotate(
        theta + 0.5 * turn, inc.accel_increment[:, j]
    )
    slaved = inc.encoder_speed[:, j, None] * unit(new_theta)
    new[:, VX:] = np.where(
        (ins == INS_ACCELEROMETER)[:, None],
        integrated,
        np.where((ins == INS_ENCODERS)[:, None], slaved, state[:, VX:]),
    )
    return new, speed


def nav_step(
    state: np.ndarray,
    inputs_j: NavInputs,
    parameters: np.ndarray,
    nominal_track_width_m: float | None = None,
) -> np.ndarray:
    """One nav step: state (K, 5) before → (K, 5) after, for a one-step ``inputs_j``."""
    if inputs_j.steps != 1:
        raise ValueError(
            f"nav_step takes a one-step NavInputs (inputs.step(j)), got {inputs_j.steps} steps"
        )
    s = check_state(state, inputs_j.runs)
    inc = step_increments(inputs_j, parameters, nominal_track_width_m)
    return _advance(s, inc, 0, float(inputs_j.dt[0]))[0]


def propagate(
    state: np.ndarray,
    inputs: NavInputs,
    parameters: np.ndarray,
    nominal_track_width_m: float | None = None,
    compiled: bool = True,
) -> NavTrajectory:
    """Run the navigation equations over all steps of ``inputs`` (a block with constant
    parameters); returns the state after every step.

    ``compiled``: one numba loop over runs and steps (:func:`fusion_arch.nav.compiled.navigate`);
    else the numpy route, vectorised over the block (cumulative sums), which is its reference
    (equal to round-off, ``tests/nav/test_compiled_navigation.py``, every fallback)."""
    s0 = check_state(state, inputs.runs)
    p = P.check_parameters(parameters, inputs.runs)
    if compiled:
        return _propagate_compiled(s0, inputs, p, nominal_track_width_m)
    inc = step_increments(inputs, p, nominal_track_width_m)
    dt = inputs.dt[None, :]
    turn = inc.heading_increment
    theta_after = s0[:, THETA, None] + np.cumsum(turn, axis=1)
    theta_before = theta_after - turn
    mid = theta_before + 0.5 * turn

    # INS velocity: cumulative sum of the accelerometer increments, restarted at slaved steps.
    ins = inc.ins_source
    increment = np.where(
        (ins == INS_ACCELEROMETER)[..., None],
        sinc(0.5 * turn)[..., None] * rotate(mid, inc.accel_increment),
        0.0,
    )
    total = np.cumsum(increment, axis=1)
    reset = ins == INS_ENCODERS
    slaved = inc.encoder_speed[..., None] * unit(theta_after)
    steps = np.arange(inputs.steps)
    last_reset = np.maximum.accumulate(np.where(reset, steps[None, :], -1), axis=1)
    runs = np.arange(inputs.runs)[:, None]
    anchor = slaved - total  # value of (v_ins − cumulative increment) fixed at a reset
    offset = np.where(
        (last_reset >= 0)[..., None],
        anchor[runs, np.maximum(last_reset, 0)],
        s0[:, None, VX:],
    )
    velocity = offset + total
    velocity_before = np.concatenate([s0[:, None, VX:], velocity[:, :-1]], axis=1)

    speed = np.where(
        inc.speed_source == SPEED_INS,
        np.sum(velocity_before * unit(theta_before), axis=-1),
        inc.encoder_speed,
    )
    position = s0[:, None, :2] + np.cumsum(arc_displacement(speed * dt, theta_before, turn), axis=1)
    states = np.concatenate([position, wrap_angle(theta_after)[..., None], velocity], axis=-1)
    return NavTrajectory(
        inputs=inputs,
        parameters=p,
        initial_state=s0,
        states=states,
        increments=inc,
        speed=speed,
        raw=inputs.raw_integrals(),
    )


def _propagate_compiled(
    s0: np.ndarray, inputs: NavInputs, p: np.ndarray, nominal_track_width_m: float | None
) -> NavTrajectory:
    from fusion_arch.nav.compiled import navigate  # numba: loaded on first use

    b_nom = inputs.nominal_track_width_m if nominal_track_width_m is None else nominal_track_width_m
    raw = inputs.raw_integrals()
    (
        states,
        speed,
        encoder_speed,
        encoder_rate,
        gyro_increment,
        accel_increment,
        heading_increment,
        track_width,
        heading_source,
        speed_source,
        ins_source,
    ) = navigate(
        contiguous(s0),
        raw,
        inputs.availability(),
        contiguous(inputs.dt),
        contiguous(p),
        float(b_nom),
    )
    increments = StepIncrements(
        encoder_speed=encoder_speed,
        encoder_rate=encoder_rate,
        gyro_increment=gyro_increment,
        accel_increment=accel_increment,
        heading_increment=heading_increment,
        track_width=track_width,
        heading_source=heading_source,
        speed_source=speed_source,
        ins_source=ins_source,
    )
    return NavTrajectory(
        inputs=inputs,
        parameters=p,
        initial_state=s0,
        states=states,
        increments=increments,
        speed=speed,
        raw=raw,
    )
