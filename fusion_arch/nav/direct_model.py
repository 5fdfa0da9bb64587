r"""Total-state model of the direct filter (docs/architecture.md §5: "the filter is the navigation loop").

References: Sasiadek & Hartana 2000 (direct configuration: the sensor outputs are the filter's
measurements); Nasir & Roth 2012 §2 (sensor models, correction form); Maybeck 1979 ch. 6
(extended Kalman filter linearisation). Every Jacobian is verified by finite differences in
``tests/nav``.

State X (16) = (x, y, θ, v, ω, a, s_L, s_R, s_D, s_g, b_g, s_ax, b_ax, s_ay, b_ay, b_c): the pose at
the start of the current filter interval (before the pose propagation step), the interval means
v [m/s], ω [rad/s], a [m/s²] of the body speed, yaw rate and longitudinal acceleration over the
interval, and the ten correction parameters (docs/architecture.md §3, PARAMETER_NAMES order).

Cycle per filter interval (t_s, t_s + ΔT]:

1. velocity prediction (:func:`predict_velocities`): v ← v + a·ΔT; a and ω random walks; the
   parameters random walks; pose unchanged. F = I + ΔT·e_v e_aᵀ; with white jerk of density q_j,
   Q_(v,a) = q_j² [[ΔT³/3, ΔT²/2], [ΔT²/2, ΔT]], Q_ωω = q_ω² ΔT, Q_pp = diag(q_p²) ΔT.
2. measurement update with the raw readings aggregated over the interval
   (:func:`aggregate_interval`; interval means). The raw reading predicted from the state inverts
   the correction ``corrected = (1 + s)·raw + b``, with b = (1 + s_D)·b_nom:

   * encoder left r_L = (v − ω·b/2)/(1 + s_L): ∂v = 1/(1+s_L), ∂ω = −b/(2(1+s_L)),
     ∂s_D = −ω·b_nom/(2(1+s_L)), ∂s_L = −h/(1+s_L);
   * encoder right r_R = (v + ω·b/2)/(1 + s_R): ∂v = 1/(1+s_R), ∂ω = b/(2(1+s_R)),
     ∂s_D = ω·b_nom/(2(1+s_R)), ∂s_R = −h/(1+s_R);
   * gyro Ω = (ω − b_g)/(1 + s_g): ∂ω = 1/(1+s_g), ∂b_g = −1/(1+s_g), ∂s_g = −h/(1+s_g);
   * accelerometer x = (a − b_ax)/(1 + s_ax): ∂a = 1/(1+s_ax), ∂b_ax = −1/(1+s_ax),
     ∂s_ax = −h/(1+s_ax);
   * accelerometer y = (v·ω − b_ay)/(1 + s_ay): ∂v = ω/(1+s_ay), ∂ω = v/(1+s_ay),
     ∂b_ay = −1/(1+s_ay), ∂s_ay = −h/(1+s_ay);
   * compass at t_c: wrap(θ + ω·(t_c − t_s) − b_c): ∂θ = 1, ∂ω = t_c − t_s, ∂b_c = −1.

   (ω = (v_R − v_L)/b, CCW positive; a_y = v·ω is the centripetal specific force, taken as
   v̄·ω̄ of the interval means; the compass innovation must be wrapped, see
   :meth:`DirectMeasurement.innovation`.)
3. pose propagation with the posterior interval velocities (:func:`propagate_pose`):
   pose ← pose ⊕ arc(v·ΔT, ω·ΔT), i.e. p ← p + vΔT·sinc(ωΔT/2)·(cos, sin)(θ + ωΔT/2),
   θ ← wrap(θ + ωΔT), with ∂p'/∂θ = J Δp, ∂p'/∂v = ΔT·sinc·u,
   ∂p'/∂ω = ΔT·vΔT·(½ sinc'(ωΔT/2) u + ½ sinc(ωΔT/2) J u), ∂θ'/∂ω = ΔT (u the mid-heading
   direction, J = [[0, −1], [1, 0]]).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.nav import parameters as P
from fusion_arch.nav.arc import arc_displacement, arc_displacement_jacobian
from fusion_arch.nav.preintegration import NavInputs

#: Names of the 16 direct-filter state components, in order.
DIRECT_STATE_NAMES: tuple[str, ...] = ("x", "y", "theta", "v", "omega", "a", *P.PARAMETER_NAMES)
N_DIRECT_STATES = 16
DX, DY, DTHETA, DV, DOMEGA, DACC = range(6)
_OFFSET = 6  # first parameter column


def _pcol(index: int) -> int:
    return _OFFSET + index


@dataclass(frozen=True)
class DirectProcessNoise:
    """Process-noise densities of the direct model (scalars, same for every run).

    ``jerk_density`` [m/s³/√Hz] drives the acceleration random walk (integrated into v),
    ``angular_acceleration_density`` [rad/s²/√Hz] the yaw-rate random walk,
    ``parameter_random_walk`` (10,) [unit/√s] the parameter random walks.
    """

    jerk_density: float = 0.0
    angular_acceleration_density: float = 0.0
    parameter_random_walk: np.ndarray = field(default_factory=lambda: np.zeros(P.N_PARAMETERS))

    def __post_init__(self) -> None:
        walk = np.asarray(self.parameter_random_walk, dtype=np.float64)
        if walk.shape != (P.N_PARAMETERS,):
            raise ValueError(
                f"parameter_random_walk must have shape ({P.N_PARAMETERS},), got {walk.shape}"
            )
        if min(self.jerk_density, self.angular_acceleration_density) < 0 or np.any(walk < 0):
            raise ValueError("noise densities must be non-negative")
        object.__setattr__(self, "parameter_random_walk", walk)

    def covariance(self, dt: float) -> np.ndarray:
        """(16, 16) discrete process noise Q over an interval dt [s]."""
        q = np.zeros((N_DIRECT_STATES, N_DIRECT_STATES))
        qj = self.jerk_density**2
        q[DV, DV] = qj * dt**3 / 3.0
        q[DV, DACC] = q[DACC, DV] = qj * dt**2 / 2.0
        q[DACC, DACC] = qj * dt
        q[DOMEGA, DOMEGA] = self.angular_acceleration_density**2 * dt
        idx = np.arange(_OFFSET, N_DIRECT_STATES)
        q[idx, idx] = self.parameter_random_walk**2 * dt
        return q


def check_direct_state(state: np.ndarray) -> np.ndarray:
    """Return ``state`` as float64 (K, 16), raising ValueError if the shape is wrong."""
    x = np.asarray(state, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != N_DIRECT_STATES:
        raise ValueError(
            f"direct state must have shape (K, {N_DIRECT_STATES}) with columns "
            f"{DIRECT_STATE_NAMES}, got {x.shape}"
        )
    return x


def direct_state(
    pose: np.ndarray,
    parameters: np.ndarray,
    speed: float | np.ndarray = 0.0,
    yaw_rate: float | np.ndarray = 0.0,
    acceleration: float | np.ndarray = 0.0,
) -> np.ndarray:
    """(K, 16) direct state from a pose (3,) or (K, 3), parameters (K, 10) and interval means."""
    p = P.check_parameters(parameters)
    k = p.shape[0]
    x = np.zeros((k, N_DIRECT_STATES))
    x[:, :3] = np.broadcast_to(np.asarray(pose, dtype=np.float64), (k, 3))
    x[:, DTHETA] = wrap_angle(x[:, DTHETA])
    x[:, DV], x[:, DOMEGA], x[:, DACC] = speed, yaw_rate, acceleration
    x[:, _OFFSET:] = p
    return x


def predict_velocities(
    state: np.ndarray, dt: float, noise: DirectProcessNoise
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Step 1: (predicted state, F (K, 16, 16), Q (16, 16)) over the interval dt."""
    x = check_direct_state(state).copy()
    x[:, DV] += x[:, DACC] * dt
    f = np.broadcast_to(np.eye(N_DIRECT_STATES), (x.shape[0], N_DIRECT_STATES, N_DIRECT_STATES))
    f = f.copy()
    f[:, DV, DACC] = dt
    return x, f, noise.covariance(dt)


def propagate_pose(
    state: np.ndarray, dt: float, compiled: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Step 3: (state with pose moved along the arc of the interval, F (K, 16, 16)).

    ``compiled``: one numba call (:func:`fusion_arch.nav.compiled.pose_advance`); else the
    numpy route below, its reference (equal to round-off, ``tests/nav/test_nav_direct_model.py``).
    """
    x = check_direct_state(state)
    if compiled:
        from fusion_arch.nav.compiled import pose_advance  # numba: loaded on first use

        return pose_advance(np.ascontiguousarray(x), float(dt))
    distance = x[:, DV] * dt
    turn = x[:, DOMEGA] * dt
    new = x.copy()
    new[:, :2] += arc_displacement(distance, x[:, DTHETA], turn)
    new[:, DTHETA] = wrap_angle(x[:, DTHETA] + turn)
    d_dist, d_heading, d_turn = arc_displacement_jacobian(distance, x[:, DTHETA], turn)
    f = np.broadcast_to(np.eye(N_DIRECT_STATES), (x.shape[0], N_DIRECT_STATES, N_DIRECT_STATES))
    f = f.copy()
    f[:, :2, DTHETA] = d_heading
    f[:, :2, DV] = d_dist * dt
    f[:, :2, DOMEGA] = d_turn * dt
    f[:, DTHETA, DOMEGA] = dt
    return new, f


def encoder_measurement(
    state: np.ndarray, nominal_track_width_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Predicted raw mean wheel speeds (K, 2) [left, right] and their Jacobian (K, 2, 16)."""
    x = check_direct_state(state)
    v, w = x[:, DV], x[:, DOMEGA]
    s_d = x[:, _pcol(P.S_TRACK)]
    half = 0.5 * (1.0 + s_d) * nominal_track_width_m
    h = np.zeros((x.shape[0], 2))
    jac = np.zeros((x.shape[0], 2, N_DIRECT_STATES))
    for row, (sign, scale) in enumerate(((-1.0, P.S_LEFT), (1.0, P.S_RIGHT))):
        one = 1.0 + x[:, _pcol(scale)]
        h[:, row] = (v + sign * w * half) / one
        jac[:, row, DV] = 1.0 / one
        jac[:, row, DOMEGA] = sign * half / one
        jac[:, row, _pcol(P.S_TRACK)] = sign * w * 0.5 * nominal_track_width_m / one
        jac[:, row, _pcol(scale)] = -h[:, row] / one
    return h, jac


def gyro_measurement(state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Predicted raw mean gyro rate (K, 1) and its Jacobian (K, 1, 16)."""
    x = check_direct_state(state)
    one = 1.0 + x[:, _pcol(P.S_GYRO)]
    h = (x[:, DOMEGA] - x[:, _pcol(P.B_GYRO)]) / one
    jac = np.zeros((x.shape[0], 1, N_DIRECT_STATES))
    jac[:, 0, DOMEGA] = 1.0 / one
    jac[:, 0, _pcol(P.B_GYRO)] = -1.0 / one
    jac[:, 0, _pcol(P.S_GYRO)] = -h / one
    return h[:, None], jac


def accelerometer_measurement(state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Predicted raw mean body accelerations (K, 2) [a_x, a_y] and their Jacobian (K, 2, 16)."""
    x = check_direct_state(state)
    v, w = x[:, DV], x[:, DOMEGA]
    one_x = 1.0 + x[:, _pcol(P.S_ACC_X)]
    one_y = 1.0 + x[:, _pcol(P.S_ACC_Y)]
    hx = (x[:, DACC] - x[:, _pcol(P.B_ACC_X)]) / one_x
    hy = (v * w - x[:, _pcol(P.B_ACC_Y)]) / one_y
    jac = np.zeros((x.shape[0], 2, N_DIRECT_STATES))
    jac[:, 0, DACC] = 1.0 / one_x
    jac[:, 0, _pcol(P.B_ACC_X)] = -1.0 / one_x
    jac[:, 0, _pcol(P.S_ACC_X)] = -hx / one_x
    jac[:, 1, DV] = w / one_y
    jac[:, 1, DOMEGA] = v / one_y
    jac[:, 1, _pcol(P.B_ACC_Y)] = -1.0 / one_y
    jac[:, 1, _pcol(P.S_ACC_Y)] = -hy / one_y
    return np.stack([hx, hy], axis=1), jac


def compass_measurement(
    state: np.ndarray, time_offsets: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Predicted raw compass headings (K, C) at t_s + offsets (C,) [s], Jacobian (K, C, 16)."""
    x = check_direct_state(state)
    offsets = np.asarray(time_offsets, dtype=np.float64)
    h = wrap_angle(
        x[:, DTHETA, None] + x[:, DOMEGA, None] * offsets[None, :] - x[:, _pcol(P.B_COMPASS), None]
    )
    jac = np.zeros((x.shape[0], offsets.size, N_DIRECT_STATES))
    jac[:, :, DTHETA] = 1.0
    jac[:, :, DOMEGA] = offsets[None, :]
    jac[:, :, _pcol(P.B_COMPASS)] = -1.0
    return h, jac


@dataclass(frozen=True)
class AggregatedReadings:
    """Raw readings of one filter interval (t_s, t_s + ΔT], interval means over the covered part.

    ``encoder_left``, ``encoder_right`` [m/s], ``gyro_rate`` [rad/s], ``accel_x``, ``accel_y``
    [m/s²] (K,), and per sensor ``coverage`` (K,) (covered fraction of ΔT) and ``available``
    (coverage ≥ min_coverage). ``encoder_sample_factor`` (K,) = Σ Δt_j² / (Σ Δt_j)² over the
    covered steps (variance of the mean of independent per-sample noise, relative to one sample).
    Compass: ``compass_offset`` (C,) t_c − t_s [s], ``compass_heading`` (K, C) raw,
    ``compass_available`` (K, C).
    """

    start_time: float
    duration: float
    encoder_left: np.ndarray
    encoder_right: np.ndarray
    gyro_rate: np.ndarray
    accel_x: np.ndarray
    accel_y: np.ndarray
    encoder_coverage: np.ndarray
    gyro_coverage: np.ndarray
    accel_coverage: np.ndarray
    encoder_available: np.ndarray
    gyro_available: np.ndarray
    accel_available: np.ndarray
    encoder_sample_factor: np.ndarray
    compass_offset: np.ndarray
    compass_heading: np.ndarray
    compass_available: np.ndarray


def aggregate_interval(block: NavInputs, min_coverage: float = 0.5) -> AggregatedReadings:
    """Interval means of the raw readings over the nav steps of ``block`` (one filter interval)."""
    return aggregate_intervals(block, None, min_coverage).readings(0, block)


@dataclass(frozen=True)
class IntervalMeans:
    """The :class:`AggregatedReadings` of every filter interval of a log at once: their start
    times and durations (M,), and each per-run field of those readings (``encoder_left`` …
    ``encoder_sample_factor``) as a (K, M) array over the M intervals in ``per_run`` (the
    compass samples are taken from each interval's block when :meth:`readings` assembles one)."""

    start_time: np.ndarray
    duration: np.ndarray
    per_run: Mapping[str, np.ndarray]

    def readings(self, m: int, block: NavInputs) -> AggregatedReadings:
        """The readings of interval ``m``, whose nav steps are ``block``."""
        return AggregatedReadings(
            start_time=float(self.start_time[m]),
            duration=float(self.duration[m]),
            **{name: values[:, m] for name, values in self.per_run.items()},
            compass_offset=np.asarray(block.compass_time - block.start_time, dtype=np.float64),
            compass_heading=np.where(block.compass_available, block.compass_heading, 0.0),
            compass_available=block.compass_available,
        )


def aggregate_intervals(
    inputs: NavInputs, blocks: Sequence[slice] | None = None, min_coverage: float = 0.5
) -> IntervalMeans:
    """Interval means of the raw readings over each of ``blocks`` — consecutive nav-step slices
    that cover ``inputs`` (:func:`~fusion_arch.nav.preintegration.filter_blocks`; None: one
    interval of every step) — in one vectorised pass (sums per interval by ``np.add.reduceat``).

    Per sensor, the mean of a reading over the interval's steps where the sensor is available,
    weighted by the step lengths Δt_j (the raw integrals are already ∫ over the step), its
    coverage (covered fraction of ΔT) and availability (coverage ≥ ``min_coverage``); the
    encoders' sample factor Σ Δt_j² / (Σ Δt_j)² over the covered steps."""
    if not 0.0 < min_coverage <= 1.0:
        raise ValueError(f"min_coverage must be in (0, 1], got {min_coverage!r}")
    if blocks is None:
        blocks = [slice(0, inputs.steps)]
    starts = np.array([b.start for b in blocks], dtype=np.intp)
    stops = np.array([b.stop for b in blocks], dtype=np.intp)
    if (
        starts.size == 0
        or starts[0] != 0
        or stops[-1] != inputs.steps
        or np.any(starts[1:] != stops[:-1])
        or np.any(stops <= starts)
    ):
        raise ValueError(
            "aggregate_intervals needs consecutive non-empty blocks covering every nav step"
        )
    dt = inputs.dt[None, :]
    duration = np.add.reduceat(inputs.dt, starts)

    def total(values: np.ndarray) -> np.ndarray:
        return np.add.reduceat(values, starts, axis=1)

    def mean(integral: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, ...]:
        span = total(np.where(mask, dt, 0.0))
        value = total(np.where(mask, integral, 0.0)) / np.where(span > 0, span, 1.0)
        coverage = span / duration[None, :]
        return np.where(span > 0, value, 0.0), coverage, coverage >= min_coverage - 1e-12

    enc = inputs.encoder_available
    left, enc_cov, enc_ok = mean(inputs.encoder_left * dt, enc)
    right, _, _ = mean(inputs.encoder_right * dt, enc)
    gyro, gyro_cov, gyro_ok = mean(inputs.gyro_integral, inputs.gyro_available)
    ax, acc_cov, acc_ok = mean(inputs.accel_x_integral, inputs.accel_available)
    ay, _, _ = mean(inputs.accel_y_integral, inputs.accel_available)
    dt_enc = np.where(enc, dt, 0.0)
    span = total(dt_enc)
    factor = total(dt_enc**2) / np.where(span > 0, span, 1.0) ** 2
    return IntervalMeans(
        start_time=inputs.time[starts] - inputs.dt[starts],
        duration=duration,
        per_run=dict(
            encoder_left=left,
            encoder_right=right,
            gyro_rate=gyro,
            accel_x=ax,
            accel_y=ay,
            encoder_coverage=enc_cov,
            gyro_coverage=gyro_cov,
            accel_coverage=acc_cov,
            encoder_available=enc_ok,
            gyro_available=gyro_ok,
            accel_available=acc_ok,
            encoder_sample_factor=factor,
        ),
    )


@dataclass(frozen=True)
class DirectMeasurement:
    """Stacked direct-filter measurements: ``observed`` and ``predicted`` (K, m), ``jacobian``
    (K, m, 16), ``valid`` (K, m) (invalid rows are zero in observed, predicted and jacobian),
    ``names`` (m,), ``angular`` (m,) bool rows whose innovation is an angle (wrapped)."""

    observed: np.ndarray
    predicted: np.ndarray
    jacobian: np.ndarray
    valid: np.ndarray
    names: tuple[str, ...]
    angular: np.ndarray

    def innovation(self) -> np.ndarray:
        """(K, m) observed − predicted, wrapped to (−π, π] on angular rows, 0 on invalid rows."""
        diff = self.observed - self.predicted
        diff = np.where(self.angular[None, :], wrap_angle(diff), diff)
        return np.where(self.valid, diff, 0.0)


def direct_measurements(
    state: np.ndarray, readings: AggregatedReadings, nominal_track_width_m: float
) -> DirectMeasurement:
    """All measurement rows of one interval: encoders (2), gyro, accelerometers (2), compass (C)."""
    x = check_direct_state(state)
    k = x.shape[0]
    h_enc, j_enc = encoder_measurement(x, nominal_track_width_m)
    h_gyr, j_gyr = gyro_measurement(x)
    h_acc, j_acc = accelerometer_measurement(x)
    h_cmp, j_cmp = compass_measurement(x, readings.compass_offset)
    observed = np.concatenate(
        [
            np.stack([readings.encoder_left, readings.encoder_right], axis=1),
            readings.gyro_rate[:, None],
            np.stack([readings.accel_x, readings.accel_y], axis=1),
            readings.compass_heading,
        ],
        axis=1,
    )
    valid = np.concatenate(
        [
            np.repeat(readings.encoder_available[:, None], 2, axis=1),
            readings.gyro_available[:, None],
            np.repeat(readings.accel_available[:, None], 2, axis=1),
            np.broadcast_to(readings.compass_available, (k, h_cmp.shape[1])),
        ],
        axis=1,
    )
    predicted = np.concatenate([h_enc, h_gyr, h_acc, h_cmp], axis=1)
    jacobian = np.concatenate([j_enc, j_gyr, j_acc, j_cmp], axis=1)
    compass_names = ("compass",) * h_cmp.shape[1]
    names = ("encoder_left", "encoder_right", "gyro", "accel_x", "accel_y", *compass_names)
    angular = np.array([name == "compass" for name in names], dtype=bool)
    return DirectMeasurement(
        observed=np.where(valid, observed, 0.0),
        predicted=np.where(valid, predicted, 0.0),
        jacobian=np.where(valid[..., None], jacobian, 0.0),
        valid=valid,
        names=names,
        angular=angular,
    )


def measurement_variances(
    readings: AggregatedReadings,
    encoder_speed_std: float,
    gyro_noise_density: float,
    accel_noise_density: float,
    compass_std: float,
) -> np.ndarray:
    """(K, m) noise variances of the rows of :func:`direct_measurements` for white sensor noise:
    encoder mean σ²·Σ Δt²/(Σ Δt)², gyro / accelerometer mean N²/T_covered, compass σ_c²."""
    k = readings.encoder_left.shape[0]
    covered = lambda c: np.maximum(c * readings.duration, 1e-300)  # noqa: E731
    enc = encoder_speed_std**2 * readings.encoder_sample_factor
    gyro = gyro_noise_density**2 / covered(readings.gyro_coverage)
    acc = accel_noise_density**2 / covered(readings.accel_coverage)
    cmp = np.full((k, readings.compass_offset.size), compass_std**2)
    return np.concatenate(
        [np.stack([enc, enc], 1), gyro[:, None], np.stack([acc, acc], 1), cmp], axis=1
    )
