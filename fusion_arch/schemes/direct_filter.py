"""Direct (total-state) extended Kalman filter: the filter *is* the navigation loop.

Sasiadek & Hartana (2000), Nasir & Roth (2012, Fig. 5): the states are the navigation quantities
themselves and the raw sensor readings are the measurements. The model is
:mod:`fusion_arch.nav.direct_model` (16 states: pose, interval-mean v, ω, a, and the ten sensor
parameters). Because it runs only at ``filter.rate_hz``, the readings of each filter interval are
aggregated into interval means (:func:`~fusion_arch.nav.direct_model.aggregate_intervals`), and
the pose advances once per interval along one constant-curvature arc. This is exact when speed
and curvature are constant over the interval (or the robot only turns in place), and otherwise
leaves a kinematic error that grows with the interval — the paper's reason to keep the robot's
dynamics out of the filter. Cycle per interval: predict v, ω, a and parameters (random walks);
EKF update with the aggregated encoder, gyro, accelerometer and compass readings (the compass
rows gated as in every scheme); move the pose along the arc of the posterior v, ω.

Process noise: white jerk ``jerk_density_m_per_s3`` and angular acceleration
``angular_acceleration_density_rad_per_s2`` (per √Hz), sized for a robot that changes speed
within a second; parameter random walks from the sensor grade.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import ModuleType
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from fusion_arch.gating import CompassGate
from fusion_arch.jit import contiguous
from fusion_arch.log import SensorLog
from fusion_arch.models.base import (
    LINEARISATION_RATE_TIME_CONSTANT_S,
    low_pass,
    standstill_white_variance,
)
from fusion_arch.models.compass import CompassHeading
from fusion_arch.models.count_phase import initial_covariance, phase_variance, with_count_phases
from fusion_arch.models.total_state import (
    N_CORE,
    TOTAL_STATE,
    AccelerometerReadings,
    DirectContext,
    GyroReading,
    WheelSpeedReadings,
    core,
)
from fusion_arch.nav import parameters as P
from fusion_arch.nav.direct_model import (
    DOMEGA,
    DV,
    DirectProcessNoise,
    direct_state,
    predict_velocities,
    propagate_pose,
)
from fusion_arch.nav.preintegration import NavInputs
from fusion_arch.schemes.base import (
    Belief,
    FilteringScheme,
    FilterSettings,
    Interval,
    IntervalMeansPlan,
    Output,
)
from fusion_arch.tuning import Tuning

if TYPE_CHECKING:  # numba: the compiled module is imported on first use
    from fusion_arch.schemes.compiled import SharedArguments

_PARAMETERS = TOTAL_STATE.group("parameters")


class DirectFilter(IntervalMeansPlan, FilteringScheme):
    """Total-state EKF at the filter rate on interval-aggregated raw readings."""

    compiled_loop_kind = "direct"
    compiled_loop_models = (WheelSpeedReadings, GyroReading, AccelerometerReadings, CompassHeading)

    kind: ClassVar[str] = "direct"
    layout = TOTAL_STATE
    required_streams: ClassVar[tuple[str, ...]] = ("encoders",)
    optional_streams: ClassVar[tuple[str, ...]] = (
        "gyro",
        "accelerometer",
        "compass",
        "magnetometer",
    )

    def __init__(
        self,
        name: str,
        filter_settings: FilterSettings,
        gating: CompassGate,
        tuning: Tuning,
        jerk_density_m_per_s3: float = 1.0,
        angular_acceleration_density_rad_per_s2: float = 1.0,
        initial_position_std_m: float = 1e-6,
        initial_heading_std_rad: float = 1e-6,
        initial_speed_std_m_per_s: float = 1e-3,
        initial_yaw_rate_std_rad_per_s: float = 1e-3,
        initial_acceleration_std_m_per_s2: float = 1e-2,
    ) -> None:
        super().__init__(name, filter_settings, gating, tuning)
        self.process_noise = DirectProcessNoise(
            jerk_density=jerk_density_m_per_s3,
            angular_acceleration_density=angular_acceleration_density_rad_per_s2,
            parameter_random_walk=tuning.random_walk(),
        )
        self.initial_std = np.array(
            [
                initial_position_std_m,
                initial_position_std_m,
                initial_heading_std_rad,
                initial_speed_std_m_per_s,
                initial_yaw_rate_std_rad_per_s,
                initial_acceleration_std_m_per_s2,
            ]
        )
        self.core_models = (
            WheelSpeedReadings(tuning.encoder_speed_std, tuning.encoder_white_std),
            GyroReading(tuning.gyro_noise_density),
            AccelerometerReadings(tuning.accel_noise_density),
            CompassHeading(tuning.compass_std**2 + gating.residual_heading_variance),
        )

    def start(self, log: SensorLog, inputs: NavInputs) -> Belief:
        k = inputs.runs
        covariance = initial_covariance(
            TOTAL_STATE, self.initial_std, self.tuning.prior_std(), self.tuning.encoder_tick_m
        )
        mean = np.zeros((k, TOTAL_STATE.size))
        mean[:, :N_CORE] = direct_state(log.initial_pose, self.tuning.prior_mean(k))
        return Belief(
            mean=mean,
            covariance=np.broadcast_to(covariance, (k, *covariance.shape)).copy(),
            extra={
                "nominal_track_width_m": inputs.nominal_track_width_m,
                "smoothed_rate": np.zeros(k),
                "smoothed_speed": np.zeros(k),
            },
        )

    def predict(self, belief: Belief, interval: Interval, navigation: None) -> DirectContext:
        block = interval.block
        readings = self.interval_readings(belief, interval)
        x, f, q = predicted_interval(
            belief.mean, readings.duration, self.process_noise, block, self.tuning.encoder_tick_m
        )
        belief.mean, belief.covariance = self.filter_settings.backend.predict(
            belief.mean, belief.covariance, f, q, propagated_mean=x
        )
        return DirectContext(
            block=block,
            readings=readings,
            state=belief.mean,
            covariance=belief.covariance,
            nominal_track_width_m=belief.extra["nominal_track_width_m"],
            linearisation_rate=belief.extra["smoothed_rate"],
            linearisation_speed=belief.extra["smoothed_speed"],
        )

    def correct(
        self, belief: Belief, interval: Interval, context: DirectContext, output: Output
    ) -> None:
        """Move the pose along the arc of the posterior interval means v, ω."""
        x16, fp16 = propagate_pose(core(belief.mean), context.readings.duration)
        # F is the identity but for its pose rows: F P Fᵀ through those rows alone
        pose_rows = np.zeros((fp16.shape[0], 3, TOTAL_STATE.size))
        pose_rows[:, :, :N_CORE] = fp16[:, :3, :]
        x = belief.mean.copy()
        x[:, :N_CORE] = x16
        belief.mean = x
        duration = context.readings.duration
        for key, column in (("smoothed_rate", DOMEGA), ("smoothed_speed", DV)):
            belief.extra[key] = low_pass(belief.extra[key], x16[:, column], duration)
        belief.covariance = transform_rows(belief.covariance, pose_rows, slice(0, 3))
        readings = context.readings
        output.pose[:, interval.index] = x[:, :3]
        output.degraded[:, interval.index] = ~(readings.encoder_available & readings.gyro_available)

    def output_times(self, inputs: NavInputs, blocks: Sequence[slice]) -> np.ndarray:
        return np.array([inputs.time[s.stop - 1] for s in blocks])

    def output_parameters(self, belief: Belief) -> tuple[np.ndarray, np.ndarray]:
        variances = np.diagonal(belief.covariance, axis1=1, axis2=2)[:, _PARAMETERS]
        return belief.mean[:, _PARAMETERS], variances

    # ------------------------------------------------------------ the compiled loop
    def _call_compiled_loop(
        self, loops: ModuleType, shared: SharedArguments, belief: Belief
    ) -> tuple[np.ndarray, np.ndarray]:
        """:func:`fusion_arch.schemes.compiled.direct_filter_loop`."""
        wheels, gyro, accelerometer, compass = self.core_models
        extra = belief.extra
        (
            belief.mean,
            belief.covariance,
            extra["smoothed_rate"],
            extra["smoothed_speed"],
            healthy,
            hits,
        ) = loops.direct_filter_loop(
            shared.log,
            shared.starts,
            shared.compass,
            loops.belief_arguments(belief, "smoothed_rate", "smoothed_speed"),
            float(extra["nominal_track_width_m"]),
            *loops.interval_mean_arguments(extra["interval_means"]),
            np.array(
                [
                    self.process_noise.jerk_density,
                    self.process_noise.angular_acceleration_density,
                    phase_variance(self.tuning.encoder_tick_m),
                ],
                dtype=np.float64,
            ),
            contiguous(self.process_noise.parameter_random_walk),
            np.array(
                [
                    wheels.encoder_speed_std**2 - wheels.encoder_white_std**2,
                    wheels.encoder_white_std**2,
                    standstill_white_variance(wheels.encoder_white_std),
                ]
            ),
            float(gyro.gyro_noise_density),
            float(accelerometer.accel_noise_density),
            np.array(
                [
                    compass.variance,
                    shared.threshold,
                    _PARAMETERS[P.PARAMETER_INDEX["b_compass"]],
                ],
                dtype=np.float64,
            ),
            shared.limits,
            shared.outputs,
            shared.records,
            LINEARISATION_RATE_TIME_CONSTANT_S,
        )
        return healthy, hits


#: what :func:`fusion_arch.schemes.compiled.direct_filter_loop` writes again
DirectFilter.compiled_loop_hooks = (
    (IntervalMeansPlan, ("plan",)),
    (
        DirectFilter,
        ("start", "predict", "correct", "output_times", "output_parameters"),
    ),
    (
        FilteringScheme,
        (
            "navigate",
            "filter_rows",
            "output_pose_covariance",
            "_update",
            "_gauss_markov_step",
            "finish",
        ),
    ),
)


def predicted_interval(
    mean: np.ndarray,
    duration: float,
    process_noise: DirectProcessNoise,
    block: NavInputs,
    tick_length_m: float,
    compiled: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x⁻ (K, 20), F, Q (K, 20, 20)) of the interval's velocity step
    (``nav.direct_model.predict_velocities``) with the count phases appended
    (``count_phase.with_count_phases``): x⁻ = F x, its core part the model's prediction.
    ``compiled``: one numba call (:func:`fusion_arch.nav.compiled.direct_prediction`); else the
    numpy route below, its reference (``tests/schemes/test_direct_filter_structure.py``)."""
    if compiled:
        from fusion_arch.nav.compiled import direct_prediction  # numba: loaded on first use

        return direct_prediction(
            contiguous(mean),
            float(duration),
            float(process_noise.jerk_density),
            float(process_noise.angular_acceleration_density),
            contiguous(process_noise.parameter_random_walk),
            contiguous(block.encoder_left),
            contiguous(block.encoder_right),
            contiguous(block.encoder_available, np.bool_),
            contiguous(block.dt),
            phase_variance(tick_length_m),
        )
    x16, f16, q16 = predict_velocities(core(mean), duration, process_noise)
    f, q = with_count_phases(f16, q16, block, tick_length_m)
    x = np.einsum("kij,kj->ki", f, mean)
    x[:, :N_CORE] = x16
    return x, f, q


def transform_rows(covariance: np.ndarray, rows: np.ndarray, index: slice) -> np.ndarray:
    """F P Fᵀ for an F that is the identity but for its rows ``index``, given as ``rows``
    (K, r, n): G = F P changes only those rows of P, and G Fᵀ only those columns of G
    (O(r n²) instead of two dense n×n products)."""
    out = covariance.copy()
    out[:, index, :] = rows @ covariance
    # columns ``index`` of G Fᵀ read only G itself (F's other rows are the identity's)
    out[:, :, index] = out @ np.swapaxes(rows, -1, -2)
    return out
