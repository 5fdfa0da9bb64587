"""Indirect feedback Kalman filter — the scheme Nasir & Roth (2012, Fig. 2 and 6) propose.

Navigation at sensor rate outside the filter; an error-state filter at ``filter.rate_hz``
estimates pose, INS-velocity and sensor-parameter errors from sensor differences; the estimates
are fed back (pose corrected, parameters compensated) and the error state is reset. See
:mod:`fusion_arch.schemes.indirect` for the loop and :mod:`fusion_arch.models.error_state` for
the models.

Parameter estimates stay inside their physical bounds (``filter.parameter_bounds``): the one
filtering loop clips them before the feedback (:mod:`fusion_arch.nav.parameter_bounds`; on the
skid-steer Jackal log with the 2012 grade's noise figures the scale corrections reached a wheel
reading halved, now clipped and counted in ``parameter_bound_hits``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.filters.gating import CompassDecisions
from fusion_arch.gating import CompassGate
from fusion_arch.jit import contiguous
from fusion_arch.models.base import LINEARISATION_RATE_TIME_CONSTANT_S, standstill_white_variance
from fusion_arch.models.compass import CompassHeading
from fusion_arch.models.count_phase import phase_variance
from fusion_arch.models.error_state import (
    ERROR_STATE,
    ErrorStateContext,
    VelocityDifference,
    YawRateDifference,
)
from fusion_arch.nav import parameters as P
from fusion_arch.nav.navigation import THETA
from fusion_arch.nav.preintegration import NavInputs
from fusion_arch.schemes.base import (
    Belief,
    Interval,
    Output,
    Record,
)
from fusion_arch.schemes.indirect import (
    CORRECTED_COLUMNS,
    INDIRECT_LOOP_HOOKS,
    PARAMETER_COLUMNS,
    IndirectScheme,
)

NAVIGATION_COLUMNS = ERROR_STATE.group("navigation")


class IndirectFeedback(IndirectScheme):
    """Error-state KF with feedback of pose and parameter corrections and error reset."""

    compiled_loop_kind = "indirect"
    compiled_loop_models = (VelocityDifference, YawRateDifference, CompassHeading)

    def correct(
        self, belief: Belief, interval: Interval, context: ErrorStateContext, output: Output
    ) -> None:
        steps, trajectory = interval.steps, context.trajectory
        belief.extra["parameters"] = belief.extra["parameters"] + belief.mean[:, PARAMETER_COLUMNS]
        state = self.retract(trajectory.final_state, belief.mean)
        belief.extra["state"] = state
        belief.mean = belief.mean.copy()
        belief.mean[:, CORRECTED_COLUMNS] = 0.0  # fed back; the count phases keep their estimate
        output.pose[:, steps] = trajectory.states[..., :3]
        output.pose[:, steps.stop - 1] = state[:, :3]
        output.degraded[:, steps] = trajectory.degraded

    def retract(self, state: np.ndarray, error: np.ndarray) -> np.ndarray:
        """The corrected navigation state, true ≈ navigation + δ̂ (heading wrapped)."""
        corrected = state + error[:, NAVIGATION_COLUMNS]
        corrected[:, THETA] = wrap_angle(corrected[:, THETA])
        return corrected

    def output_parameters(self, belief: Belief) -> tuple[np.ndarray, np.ndarray]:
        return belief.extra["parameters"], self.parameter_variances(belief)


def run_indirect_loop(
    scheme: IndirectScheme,
    gating: CompassGate,
    belief: Belief,
    inputs: NavInputs,
    blocks: Sequence[slice],
    decisions: CompassDecisions,
    output: Output,
    record: Record,
    invariant: bool,
    feedforward: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """The call of :func:`fusion_arch.schemes.compiled.indirect_feedback_loop` for an indirect
    scheme: feedback, right-invariant coordinates (``invariant``) or feed-forward
    (``feedforward``, :mod:`.indirect_feedforward`)."""
    from fusion_arch.schemes import compiled as loops  # numba: loaded on first use

    shared = loops.SharedArguments.of(scheme, gating, inputs, blocks, decisions, output, record)
    velocity, rate, compass = scheme.core_models
    noise = scheme.transition.noise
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
        tuple(
            contiguous(a)
            for a in (
                belief.mean,
                belief.covariance,
                extra["state"],
                extra["parameters"],
                extra["previous_rate"],
            )
        ),
        float(extra["nominal_track_width_m"]),
        np.array(
            [
                noise.encoder_speed_std,
                noise.gyro_noise_density,
                noise.accel_noise_density,
                phase_variance(scheme.transition.tick_length_m),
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
        invariant,
        feedforward,
    )
    if not inside:
        raise ValueError("pose queries must lie inside the nav block")
    shared.finish(decisions)
    return healthy, hits


#: the shared loop's hooks and this scheme's correction, which its compiled loop writes again
IndirectFeedback.compiled_loop_hooks = (
    *INDIRECT_LOOP_HOOKS,
    (IndirectFeedback, ("correct", "retract", "output_parameters")),
)
