"""Gyrodometry (Borenstein & Feng, ICRA 1996): odometry whose heading switches to the gyro where
the two disagree.

Per navigation step the gyro and encoder yaw rates are compared; where |ω_gyro − ω_enc| exceeds
``threshold_deg_per_s`` (a bump, slip or wheel-scale event the encoders mis-measure) the step's
heading increment comes from the gyro, otherwise from the encoders (whose short-term yaw is
drift-free). The gyro is used with its prior-mean scale and a bias taken, as Borenstein & Feng
do, from the robot standing still: the mean raw rate over the first ``calibration_s`` seconds
of steps whose encoders read zero speed. No filter: ``filter.rate_hz`` is ignored.

``threshold_deg_per_s = 0`` is *odometry + gyro*: the heading integrates the gyro on every step
it has, the encoders give the speed (conf/scheme/odometry_gyro.yaml) — what a ROS user gets from
wheel odometry fused with an IMU's yaw rate, and issue 9's baseline on recorded logs.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from fusion_arch.estimate import Estimate
from fusion_arch.gating import CompassGate
from fusion_arch.log import SensorLog
from fusion_arch.nav import preintegrate, step_increments
from fusion_arch.nav.parameters import PARAMETER_NAMES
from fusion_arch.schemes.base import FilterSettings, Scheme, SchemeDescription
from fusion_arch.schemes.baselines import navigate_without_filter, without_inertial
from fusion_arch.tuning import Tuning

B_GYRO = PARAMETER_NAMES.index("b_gyro")
#: per navigation step: gyro rate, rate difference, threshold test (for the flop model)
RATE_COMPARISON_FLOPS = 5


class Gyrodometry(Scheme):
    """Encoder odometry, gyro heading where gyro and encoders disagree beyond a threshold."""

    required_streams: ClassVar[tuple[str, ...]] = ("encoders",)
    optional_streams: ClassVar[tuple[str, ...]] = ("gyro",)
    uses_filter: ClassVar[bool] = False

    def __init__(
        self,
        name: str,
        filter_settings: FilterSettings,
        gating: CompassGate,
        tuning: Tuning,
        threshold_deg_per_s: float = 3.0,
        calibration_s: float = 1.0,
    ) -> None:
        super().__init__(name, filter_settings, gating, tuning)
        if not threshold_deg_per_s >= 0 or not calibration_s >= 0:
            raise ValueError(
                "gyrodometry needs threshold_deg_per_s >= 0 (0: always the gyro heading) and"
                " calibration_s >= 0"
            )
        self.threshold = float(np.radians(threshold_deg_per_s))
        self.calibration_s = float(calibration_s)

    def description(self) -> SchemeDescription:
        return SchemeDescription(
            kind="baseline",
            state=None,
            streams=self.streams,
            step_operations=RATE_COMPARISON_FLOPS,
        )

    def _estimate(self, log: SensorLog) -> Estimate:
        inputs = preintegrate(log)
        parameters = self.tuning.prior_mean(inputs.runs)
        parameters[:, B_GYRO] = self._standstill_bias(inputs, parameters)
        inc = step_increments(inputs, parameters, inputs.nominal_track_width_m)
        gyro_rate = inc.gyro_increment / inputs.dt[None, :]
        # threshold 0: the gyro on every step, also where gyro and wheels agree exactly (at rest)
        disagree = (
            np.abs(gyro_rate - inc.encoder_rate) > self.threshold
            if self.threshold > 0
            else np.ones(gyro_rate.shape, dtype=bool)
        )
        compass_t = log.streams["compass"].t if log.has("compass") else inputs.compass_time[:0]
        return navigate_without_filter(
            self.name,
            log.initial_pose,
            without_inertial(inputs, disagree),
            parameters,
            compass_t,
            ~(inputs.encoder_available & inputs.gyro_available),
        )

    def _standstill_bias(self, inputs, parameters: np.ndarray) -> np.ndarray:
        """Mean corrected-scale gyro rate over still steps of the calibration window (K,)."""
        early = (inputs.time <= inputs.start_time + self.calibration_s)[None, :]
        still = early & inputs.gyro_available & inputs.encoder_available
        still &= (inputs.encoder_left == 0) & (inputs.encoder_right == 0)
        span = np.sum(np.where(still, inputs.dt[None, :], 0.0), axis=1)
        scale = 1.0 + parameters[:, PARAMETER_NAMES.index("s_gyro")]
        turned = np.sum(np.where(still, inputs.gyro_integral, 0.0), axis=1) * scale
        # corrected rate = (1+s)·raw + b = 0 while still  ⇒  b = −(1+s)·mean raw
        return np.where(span > 0, -turned / np.where(span > 0, span, 1.0), parameters[:, B_GYRO])
