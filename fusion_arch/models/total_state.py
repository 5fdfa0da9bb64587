r"""Total-state models of the direct filter: interval transition and raw-reading rows.

The maths — the 16-state total state (pose at the interval start, interval-mean v, ω, a, the ten
parameters), its velocity prediction, pose advance and the raw readings predicted from it — is
derived in :mod:`fusion_arch.nav.direct_model` (Sasiadek & Hartana 2000; Nasir & Roth 2012 §2);
this module wraps it as models that own their noise:

* :class:`DirectContext`: the direct filter's view of one interval (pose query included, so the
  generic compass rows of :mod:`fusion_arch.models.compass` serve it too, as the reference of its
  one-call ``compass_rows``);
* :class:`WheelSpeedReadings` (2 rows), :class:`GyroReading` (1), :class:`AccelerometerReadings`
  (2): y = z − h(x̂⁻), H = ∂h/∂x at the predicted state x̂⁻, R for white sensor noise of the
  interval means (:func:`~fusion_arch.nav.direct_model.measurement_variances`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fusion_arch.jit import contiguous
from fusion_arch.models.base import (
    MeasurementModel,
    MeasurementRows,
    StateLayout,
    speed_sample_variance,
    standstill_white_variance,
)
from fusion_arch.models.count_phase import END, N_PHASES, PHASE_NAMES, START
from fusion_arch.nav import parameters as P
from fusion_arch.nav.arc import arc_displacement, arc_displacement_jacobian
from fusion_arch.nav.direct_model import (
    DIRECT_STATE_NAMES,
    DOMEGA,
    DTHETA,
    DV,
    DX,
    DY,
    AggregatedReadings,
    accelerometer_measurement,
    encoder_measurement,
    gyro_measurement,
)
from fusion_arch.nav.preintegration import NavInputs

#: The total-state layout: the 16 states of ``nav.direct_model`` (pose at the interval start,
#: interval-mean v, ω, a, the ten parameters) and the four encoder count phases
#: (:mod:`.count_phase`).
TOTAL_STATE = StateLayout(
    names=(*DIRECT_STATE_NAMES, *PHASE_NAMES),
    groups={
        "pose": DIRECT_STATE_NAMES[:3],
        "motion": DIRECT_STATE_NAMES[3:6],
        "parameters": DIRECT_STATE_NAMES[6:],
        "count_phases": PHASE_NAMES,
    },
)
_PARAMETER_COLUMNS = TOTAL_STATE.group("parameters")
N_CORE = len(DIRECT_STATE_NAMES)
_PHASES = slice(N_CORE, N_CORE + N_PHASES)


def core(state: np.ndarray) -> np.ndarray:
    """(K, 16) the ``nav.direct_model`` part of a total state."""
    return state[:, :N_CORE]


def padded(jacobian: np.ndarray) -> np.ndarray:
    """A ``nav.direct_model`` Jacobian (..., 16) with zero count-phase columns (..., 20)."""
    out = np.zeros((*jacobian.shape[:-1], TOTAL_STATE.size))
    out[..., :N_CORE] = jacobian
    return out


@dataclass(frozen=True)
class DirectContext:
    """The direct filter's view of one filter interval: predicted state x̂⁻ (K, 16), its
    covariance, the interval's aggregated readings and nav block."""

    block: NavInputs
    readings: AggregatedReadings
    state: np.ndarray
    covariance: np.ndarray
    nominal_track_width_m: float
    #: (K,) [rad/s] yaw rate and (K,) [m/s] speed of earlier intervals, low-passed: where the
    #: wheel rows' calibration columns are evaluated
    linearisation_rate: np.ndarray | None = None
    linearisation_speed: np.ndarray | None = None

    def linear_prediction(self, jacobian: np.ndarray) -> np.ndarray:
        """Zero: the rows are linearised at the prior mean itself."""
        return np.zeros(jacobian.shape[:2])

    def heading_at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """θ(t) = θ_s + ω·(t − t_s) along the interval's arc; ∂ = e_θ + (t − t_s)·e_ω."""
        offsets = np.asarray(times, dtype=np.float64) - self.readings.start_time
        x = self.state
        heading = x[:, DTHETA, None] + x[:, DOMEGA, None] * offsets[None, :]
        jacobian = np.zeros((x.shape[0], offsets.size, TOTAL_STATE.size))
        jacobian[:, :, DTHETA] = 1.0
        jacobian[:, :, DOMEGA] = offsets[None, :]
        return heading, jacobian

    def compass_rows(
        self, variance: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(innovation, H, variance, valid) (K, C) of ``models.compass.CompassHeading`` for the
        block's compass samples in one numba call
        (:func:`fusion_arch.nav.compiled.direct_compass_rows`); the model's generic route
        through :meth:`heading_at` and :meth:`parameter` is its reference (equal to round-off,
        ``tests/models/test_models.py``)."""
        from fusion_arch.nav.compiled import direct_compass_rows  # numba: loaded on first use

        block = self.block
        return direct_compass_rows(
            contiguous(self.state),
            float(self.readings.start_time),
            contiguous(block.compass_time),
            contiguous(block.compass_heading),
            contiguous(block.compass_available, np.bool_),
            int(_PARAMETER_COLUMNS[P.PARAMETER_INDEX["b_compass"]]),
            float(variance),
        )

    def position_at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """p(t) = p_s + arc(v·τ, θ_s, ω·τ), τ = t − t_s, along the interval's arc; its Jacobian
        wrt x, y (I), θ, v and ω (``nav.arc.arc_displacement_jacobian``)."""
        offsets = np.asarray(times, dtype=np.float64) - self.readings.start_time
        x = self.state
        distance = x[:, DV, None] * offsets[None, :]
        heading = np.broadcast_to(x[:, DTHETA, None], distance.shape)
        turn = x[:, DOMEGA, None] * offsets[None, :]
        position = x[:, None, :2] + arc_displacement(distance, heading, turn)
        d_dist, d_heading, d_turn = arc_displacement_jacobian(distance, heading, turn)
        jacobian = np.zeros((x.shape[0], offsets.size, 2, TOTAL_STATE.size))
        jacobian[..., 0, DX] = jacobian[..., 1, DY] = 1.0
        jacobian[..., DTHETA] = d_heading
        jacobian[..., DV] = d_dist * offsets[None, :, None]
        jacobian[..., DOMEGA] = d_turn * offsets[None, :, None]
        return position, jacobian

    def parameter(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        column = _PARAMETER_COLUMNS[P.PARAMETER_INDEX[name]]
        jacobian = np.zeros((self.state.shape[0], TOTAL_STATE.size))
        jacobian[:, column] = 1.0
        return self.state[:, column], jacobian


def _variance_of_mean(noise_density: float, coverage: np.ndarray, duration: float) -> np.ndarray:
    """N²/T_covered: variance of an interval mean of white noise of density N."""
    return noise_density**2 / np.maximum(coverage * duration, 1e-300)


class WheelSpeedReadings(MeasurementModel):
    """Raw interval-mean wheel speeds r_L,R = (v ∓ ω·b/2)/(1 + s_L,R) − (ε_e − ε_s)/ΔT (2 rows).

    The tick errors of the interval telescope to its count phases (:mod:`.count_phase`):
    columns −1/ΔT (ε_e) and +1/ΔT (ε_s) of the wheel's own phases when the encoder covers the
    whole interval, so the prior v̂, ω̂ — which hold the previous interval's tick error, shared
    with this reading through ε_s — are correlated with it through the state, as the filter
    assumes. R = σ²·Σ Δt_j²/(Σ Δt_j)² with σ the full per-sample noise (ticks included), which
    counts the tick variance a second time on purpose: the interval-mean model (constant v, ω over
    the interval) has errors of its own, and with R of the white speed noise alone the filter was
    overconfident at 1 Hz (paper_corridor, 20 runs: pose NEES 416, final error 0.157 m against
    0.050 m). H at the predicted x̂⁻ (``direct_model.encoder_measurement``), except the
    calibration columns — ∂/∂s_D = ±ω b_nom/(2(1 + s)), ∂/∂s_L,R = −(v ∓ ω b/2)/(1 + s)² —
    evaluated at the yaw rate and speed of earlier intervals, low-passed
    (``models.base.low_pass``): at the prior v̂, ω̂, which hold the previous readings' errors,
    s_track ended −0.021 at 100 Hz (4.7 standard errors of the 20-run mean) and s_L, s_R 5.7 SE
    off on a magnetically clean corridor.
    """

    stream = "encoders"
    row_names = ("encoder_left", "encoder_right")

    def __init__(self, encoder_speed_std: float, encoder_white_std: float = 0.0) -> None:
        self.encoder_speed_std = float(encoder_speed_std)
        self.encoder_white_std = min(float(encoder_white_std), self.encoder_speed_std)

    def measure(self, context: DirectContext, compiled: bool = True) -> MeasurementRows:
        """The two rows. ``compiled``: one numba call
        (:func:`fusion_arch.nav.compiled.wheel_speed_rows`); else the numpy route below, its
        reference (equal to round-off, ``tests/models/test_models.py``)."""
        if compiled:
            return self._compiled_rows(context)
        r = context.readings
        x = context.state
        h, jacobian = encoder_measurement(core(x), context.nominal_track_width_m)
        jacobian = padded(jacobian)
        if context.linearisation_rate is not None and context.linearisation_speed is not None:
            track_column = _PARAMETER_COLUMNS[P.S_TRACK]
            half_nominal = 0.5 * context.nominal_track_width_m
            half = (1.0 + x[:, track_column]) * half_nominal
            rate, speed = context.linearisation_rate, context.linearisation_speed
            for w, (sign, scale) in enumerate(((-1.0, P.S_LEFT), (1.0, P.S_RIGHT))):
                column = _PARAMETER_COLUMNS[scale]
                one = 1.0 + x[:, column]
                jacobian[:, w, track_column] = sign * rate * half_nominal / one
                jacobian[:, w, column] = -(speed + sign * rate * half) / one**2
        whole = r.encoder_coverage >= 1.0 - 1e-9  # (K,)
        per_second = np.where(whole, 1.0 / r.duration, 0.0)
        phases = x[:, _PHASES]
        for w in range(2):
            jacobian[:, w, N_CORE + START.start + w] = per_second
            jacobian[:, w, N_CORE + END.start + w] = -per_second
            h[:, w] = h[:, w] - per_second * (phases[:, END.start + w] - phases[:, START.start + w])
        observed = np.stack([r.encoder_left, r.encoder_right], axis=1)
        # standing still (every reading exactly 0): the white part at its standstill figure
        per_sample = speed_sample_variance(
            self.encoder_speed_std, self.encoder_white_std, context.block
        )
        variance = per_sample * r.encoder_sample_factor
        valid = np.repeat(r.encoder_available[:, None], 2, axis=1)
        return MeasurementRows.build(
            observed - h,
            jacobian,
            np.stack([variance, variance], axis=1),
            valid,
            ("encoder_left", "encoder_right"),
        )

    def _compiled_rows(self, context: DirectContext) -> MeasurementRows:
        from fusion_arch.nav.compiled import wheel_speed_rows  # numba: loaded on first use

        r, block = context.readings, context.block
        rate, speed = context.linearisation_rate, context.linearisation_speed
        linearised = rate is not None and speed is not None
        runs = context.state.shape[0]
        white = self.encoder_white_std
        rows = wheel_speed_rows(
            contiguous(context.state),
            float(context.nominal_track_width_m),
            contiguous(rate if linearised else np.zeros(runs)),
            contiguous(speed if linearised else np.zeros(runs)),
            linearised,
            contiguous(r.encoder_coverage),
            float(r.duration),
            contiguous(r.encoder_left),
            contiguous(r.encoder_right),
            contiguous(r.encoder_available, np.bool_),
            contiguous(r.encoder_sample_factor),
            contiguous(block.encoder_left),
            contiguous(block.encoder_right),
            block.availability(),
            self.encoder_speed_std**2 - white**2,
            white**2,
            standstill_white_variance(white),
        )
        return MeasurementRows.from_kernel(rows, self.row_names)


class GyroReading(MeasurementModel):
    """Raw interval-mean gyro rate Ω = (ω − b_g)/(1 + s_g) (1 row); R = N_g²/T_covered."""

    stream = "gyro"
    row_names = ("gyro",)

    def __init__(self, gyro_noise_density: float) -> None:
        self.gyro_noise_density = float(gyro_noise_density)

    def measure(self, context: DirectContext, compiled: bool = True) -> MeasurementRows:
        """The row. ``compiled``: one numba call (:func:`fusion_arch.nav.compiled.gyro_rows`);
        else the numpy route below, its reference (``tests/models/test_models.py``)."""
        r = context.readings
        if compiled:
            from fusion_arch.nav.compiled import gyro_rows  # numba: loaded on first use

            rows = gyro_rows(
                contiguous(context.state),
                contiguous(r.gyro_rate),
                contiguous(r.gyro_coverage),
                float(r.duration),
                contiguous(r.gyro_available, np.bool_),
                self.gyro_noise_density,
            )
            return MeasurementRows.from_kernel(rows, self.row_names)
        h, jacobian = gyro_measurement(core(context.state))
        jacobian = padded(jacobian)
        variance = _variance_of_mean(self.gyro_noise_density, r.gyro_coverage, r.duration)
        return MeasurementRows.build(
            r.gyro_rate[:, None] - h,
            jacobian,
            variance[:, None],
            r.gyro_available[:, None],
            ("gyro",),
        )


class AccelerometerReadings(MeasurementModel):
    """Raw interval-mean accelerations (a − b_ax)/(1 + s_ax), (v·ω − b_ay)/(1 + s_ay) (2 rows);
    R = N_a²/T_covered (a_y = v̄·ω̄ of the interval means is exact only to first order)."""

    stream = "accelerometer"
    row_names = ("accel_x", "accel_y")

    def __init__(self, accel_noise_density: float) -> None:
        self.accel_noise_density = float(accel_noise_density)

    def measure(self, context: DirectContext, compiled: bool = True) -> MeasurementRows:
        """The two rows. ``compiled``: one numba call
        (:func:`fusion_arch.nav.compiled.accelerometer_rows`); else the numpy route below, its
        reference (``tests/models/test_models.py``)."""
        r = context.readings
        if compiled:
            from fusion_arch.nav.compiled import accelerometer_rows  # numba: loaded on use

            rows = accelerometer_rows(
                contiguous(context.state),
                contiguous(r.accel_x),
                contiguous(r.accel_y),
                contiguous(r.accel_coverage),
                float(r.duration),
                contiguous(r.accel_available, np.bool_),
                self.accel_noise_density,
            )
            return MeasurementRows.from_kernel(rows, self.row_names)
        h, jacobian = accelerometer_measurement(core(context.state))
        jacobian = padded(jacobian)
        variance = _variance_of_mean(self.accel_noise_density, r.accel_coverage, r.duration)
        valid = np.repeat(r.accel_available[:, None], 2, axis=1)
        return MeasurementRows.build(
            np.stack([r.accel_x, r.accel_y], axis=1) - h,
            jacobian,
            np.stack([variance, variance], axis=1),
            valid,
            ("accel_x", "accel_y"),
        )


__all__ = [
    "TOTAL_STATE",
    "AccelerometerReadings",
    "DirectContext",
    "GyroReading",
    "WheelSpeedReadings",
]
