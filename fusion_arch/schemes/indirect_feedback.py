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

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.models.compass import CompassHeading
from fusion_arch.models.error_state import (
    ERROR_STATE,
    ErrorStateContext,
    VelocityDifference,
    YawRateDifference,
)
from fusion_arch.nav.navigation import THETA
from fusion_arch.schemes.base import (
    Belief,
    Interval,
    Output,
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


#: the shared loop's hooks and this scheme's correction, which its compiled loop writes again
IndirectFeedback.compiled_loop_hooks = (
    *INDIRECT_LOOP_HOOKS,
    (IndirectFeedback, ("correct", "retract", "output_parameters")),
)
