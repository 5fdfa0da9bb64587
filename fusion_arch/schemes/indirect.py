"""Indirect (error-state) Kalman filtering, shared by the feedback and feed-forward schemes.

Navigation equations (``fusion_arch.nav.navigation``) run at sensor rate outside the filter,
with the current parameter estimates. At ``filter.rate_hz`` the error-state filter
(:mod:`fusion_arch.models.error_state`: δ = true − navigation, 15 states: pose, INS velocity and
the ten sensor parameters) propagates its covariance with the exact product of the per-step error
transitions of the interval, δ(t_f) = Φ δ(t_s) + w, and updates with sensor *differences*
(Nasir & Roth 2012 §2; Maybeck 1979 ch. 6): INS minus encoder velocity, encoder minus gyro yaw
rate, and compass minus navigation heading for each compass sample the gate accepts. Every H is
evaluated at quantities that hold none of the noise of the readings being processed (the models'
docstrings say where), and the encoder tick quantisation enters through four count-phase states
(:mod:`fusion_arch.models.count_phase`), 19 error states in all.

The two schemes differ in one step, :meth:`IndirectScheme.correct`:

* *Feedback* (:mod:`.indirect_feedback`): the estimate corrects the navigation state and the
  parameters (true ≈ estimate + δ̂) and δ̂ is reset to zero, so the linearisation point follows
  the corrected solution.
* *Feed-forward* (:mod:`.indirect_feedforward`): δ̂ is kept and propagated, δ̂ ← Φ δ̂; the output
  is navigation + δ̂, while the navigation (and the linearisation) runs on the prior parameters
  and drifts.
"""

from __future__ import annotations

import abc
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
    low_pass_keep,
    standstill_white_variance,
)
from fusion_arch.models.compass import CompassHeading
from fusion_arch.models.count_phase import initial_covariance, phase_variance
from fusion_arch.models.error_state import (
    ERROR_STATE,
    ErrorStateContext,
    ErrorStateTransition,
    VelocityDifference,
    YawRateDifference,
)
from fusion_arch.nav import parameters as P
from fusion_arch.nav.error_model import ErrorStateNoise
from fusion_arch.nav.navigation import NavTrajectory, initial_state, propagate
from fusion_arch.nav.preintegration import NavInputs
from fusion_arch.schemes.base import (
    Belief,
    FilteringScheme,
    FilterSettings,
    Interval,
    Output,
)
from fusion_arch.tuning import Tuning

if TYPE_CHECKING:  # numba: the compiled module is imported on first use
    from fusion_arch.schemes.compiled import SharedArguments

#: columns of the parameter errors in the error state (PARAMETER_NAMES order)
PARAMETER_COLUMNS = ERROR_STATE.group("parameters")
#: columns of what a correction feeds back: navigation and parameter errors (not count phases)
CORRECTED_COLUMNS = np.concatenate([ERROR_STATE.group("navigation"), PARAMETER_COLUMNS])


class IndirectScheme(FilteringScheme):
    """Error-state Kalman filter beside sensor-rate navigation; subclasses choose the correction."""

    kind: ClassVar[str] = "indirect"
    layout = ERROR_STATE
    required_streams: ClassVar[tuple[str, ...]] = ("encoders",)
    optional_streams: ClassVar[tuple[str, ...]] = (
        "gyro",
        "accelerometer",
        "compass",
        "magnetometer",
    )
    #: the compiled loop works in the right-invariant coordinates (``invariant_ekf``)
    invariant_loop: ClassVar[bool] = False

    def __init__(
        self,
        name: str,
        filter_settings: FilterSettings,
        gating: CompassGate,
        tuning: Tuning,
        initial_position_std_m: float = 1e-6,
        initial_heading_std_rad: float = 1e-6,
        initial_velocity_std_m_per_s: float = 1e-3,
        across_velocity_variance_ratio: float = 1.0,
    ) -> None:
        super().__init__(name, filter_settings, gating, tuning)
        self.initial_std = np.array(
            [initial_position_std_m, initial_position_std_m, initial_heading_std_rad]
            + [initial_velocity_std_m_per_s] * 2
        )
        if np.any(self.initial_std < 0):
            raise ValueError("initial standard deviations must be non-negative")
        self.transition = ErrorStateTransition(
            ErrorStateNoise(
                encoder_speed_std=tuning.encoder_white_std,
                gyro_noise_density=tuning.gyro_noise_density,
                accel_noise_density=tuning.accel_noise_density,
                parameter_random_walk=tuning.random_walk(),
            ),
            tick_length_m=tuning.encoder_tick_m,
        )
        self.core_models = (
            VelocityDifference(
                tuning.encoder_speed_std, across_velocity_variance_ratio, tuning.encoder_white_std
            ),
            YawRateDifference(
                tuning.gyro_noise_density, tuning.encoder_tick_m, tuning.encoder_white_std
            ),
            CompassHeading(tuning.compass_std**2 + gating.residual_heading_variance),
        )

    def start(self, log: SensorLog, inputs: NavInputs) -> Belief:
        k = inputs.runs
        covariance = initial_covariance(
            ERROR_STATE, self.initial_std, self.tuning.prior_std(), self.tuning.encoder_tick_m
        )
        return Belief(
            mean=np.zeros((k, ERROR_STATE.size)),
            covariance=np.broadcast_to(covariance, (k, *covariance.shape)).copy(),
            extra={
                "state": initial_state(log.initial_pose, k),
                "parameters": self.tuning.prior_mean(k),
                "nominal_track_width_m": inputs.nominal_track_width_m,
                "previous_rate": np.zeros(k),
            },
        )

    def navigate(self, belief: Belief, interval: Interval) -> NavTrajectory:
        return propagate(
            belief.extra["state"],
            interval.block,
            belief.extra["parameters"],
            belief.extra["nominal_track_width_m"],
        )

    def predict(
        self, belief: Belief, interval: Interval, navigation: NavTrajectory
    ) -> ErrorStateContext:
        b_nom = belief.extra["nominal_track_width_m"]
        transition, process_noise = self.error_transition(belief, navigation)
        belief.extra["error_before"] = belief.mean
        propagated = (
            np.einsum("kij,kj->ki", transition, belief.mean) if self.propagates_error_mean else None
        )
        belief.mean, belief.covariance = self.filter_settings.backend.predict(
            belief.mean, belief.covariance, transition, process_noise, propagated_mean=propagated
        )
        context = ErrorStateContext(
            block=interval.block,
            trajectory=navigation,
            parameters=belief.extra["parameters"],
            error=belief.mean,
            covariance=belief.covariance,
            nominal_track_width_m=b_nom,
            previous_rate=belief.extra["previous_rate"],
        )
        belief.extra["previous_rate"] = _smoothed_gyro_rate(
            navigation, belief.extra["previous_rate"]
        )
        return context

    def error_transition(
        self, belief: Belief, navigation: NavTrajectory
    ) -> tuple[np.ndarray, np.ndarray]:
        """Φ and Q_d of the block in the filter's error coordinates (default: δ = true − nav)."""
        return self.transition.block(navigation)

    def output_times(self, inputs: NavInputs, blocks: Sequence[slice]) -> np.ndarray:
        return inputs.time.copy()

    @abc.abstractmethod
    def correct(
        self, belief: Belief, interval: Interval, context: ErrorStateContext, output: Output
    ) -> None:
        """Feedback or feed-forward (module docstring)."""

    def parameter_variances(self, belief: Belief) -> np.ndarray:
        return np.diagonal(belief.covariance, axis1=1, axis2=2)[:, PARAMETER_COLUMNS]

    # ------------------------------------------------------------ the compiled loop
    def _call_compiled_loop(
        self, loops: ModuleType, shared: SharedArguments, belief: Belief
    ) -> tuple[np.ndarray, np.ndarray]:
        """:func:`fusion_arch.schemes.compiled.indirect_feedback_loop`: feedback, in the
        right-invariant coordinates where :attr:`invariant_loop`, or feed-forward where the
        scheme propagates its error mean (:attr:`propagates_error_mean`) instead of feeding it
        back."""
        velocity, rate, compass = self.core_models
        noise = self.transition.noise
        extra = belief.extra
        (
            belief.mean,
            belief.covariance,
            extra["state"],
            extra["parameters"],
            extra["previous_rate"],
            healthy,
            hits,
            inside,
        ) = loops.indirect_feedback_loop(
            shared.log,
            shared.starts,
            shared.compass,
            loops.belief_arguments(belief, "state", "parameters", "previous_rate"),
            float(extra["nominal_track_width_m"]),
            np.array(
                [
                    noise.encoder_speed_std,
                    noise.gyro_noise_density,
                    noise.accel_noise_density,
                    phase_variance(self.transition.tick_length_m),
                ],
                dtype=np.float64,
            ),
            contiguous(noise.parameter_random_walk),
            np.array(
                [
                    velocity.encoder_speed_std**2 - velocity.encoder_white_std**2,
                    velocity.encoder_white_std**2,
                    standstill_white_variance(velocity.encoder_white_std),
                    velocity.across_variance_ratio,
                ]
            ),
            np.array(
                [
                    rate.gyro_noise_density,
                    rate.encoder_tick_m,
                    rate.encoder_white_std**2,
                    standstill_white_variance(rate.encoder_white_std),
                ]
            ),
            np.array(
                [
                    compass.variance,
                    shared.threshold,
                    P.PARAMETER_INDEX["b_compass"],
                    ERROR_STATE.index("db_compass"),
                ],
                dtype=np.float64,
            ),
            shared.limits,
            shared.outputs,
            shared.records,
            LINEARISATION_RATE_TIME_CONSTANT_S,
            self.invariant_loop,
            self.propagates_error_mean,
        )
        if not inside:
            raise ValueError("pose queries must lie inside the nav block")
        return healthy, hits


def _smoothed_gyro_rate(
    trajectory: NavTrajectory, previous: np.ndarray, compiled: bool = True
) -> np.ndarray:
    """(K,) [rad/s] corrected gyro rate low-passed over the blocks so far
    (:func:`~fusion_arch.models.base.low_pass`), for the next block's yaw-rate Jacobian. From earlier blocks only,
    so it holds none of the next block's gyro noise; smoothed, because the last block's gyro
    noise is also in the estimates that update produced (its count phases, parameters), and an
    H made of it correlates with them (measured on paper_corridor at 100 Hz, 10 runs: the last
    block's rate alone gave s_track −0.12 after 25 s, 6 prior σ; smoothed −0.013).
    ``compiled``: one numba call (:func:`fusion_arch.nav.compiled.smoothed_gyro_rate`); else
    the numpy route below, its reference (``tests/schemes/test_indirect_helpers.py``)."""
    duration = float(np.sum(trajectory.inputs.dt))
    if compiled:
        from fusion_arch.nav.compiled import smoothed_gyro_rate  # numba: loaded on first use

        return smoothed_gyro_rate(
            trajectory.inputs.availability(),
            contiguous(trajectory.inputs.dt),
            contiguous(trajectory.increments.gyro_increment),
            contiguous(previous),
            low_pass_keep(duration),
        )
    available = trajectory.inputs.gyro_available
    span = np.sum(np.where(available, trajectory.inputs.dt[None, :], 0.0), axis=1)
    turned = np.sum(np.where(available, trajectory.increments.gyro_increment, 0.0), axis=1)
    rate = np.where(span > 0, turned / np.where(span > 0, span, 1.0), previous)
    return low_pass(previous, rate, duration)


#: (class, hooks) of the shared loop whose code the indirect schemes' compiled loop
#: (:func:`fusion_arch.schemes.compiled.indirect_feedback_loop`) writes again; each scheme adds
#: its own correction hooks: a scheme that overrides one of them runs the Python loop
INDIRECT_LOOP_HOOKS: tuple[tuple[type, tuple[str, ...]], ...] = (
    (IndirectScheme, ("navigate", "predict", "error_transition", "start", "output_times")),
    (
        FilteringScheme,
        (
            "plan",
            "filter_rows",
            "output_pose_covariance",
            "_update",
            "_gauss_markov_step",
            "finish",
        ),
    ),
)
