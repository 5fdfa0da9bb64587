"""Indirect feed-forward Kalman filter (Sasiadek & Hartana 2000; Maybeck 1979 §6.8).

The same error-state filter as :mod:`.indirect_feedback`, but the estimated errors are only added
to the output: the navigation keeps running on the prior parameters and is never corrected, so
it drifts, and the linearisation with it. Between updates the output is navigation plus the last
estimate propagated through the error dynamics, δ(t_j) = Φ_{j←s} δ̂(t_s) (the per-step
transitions of ``nav.error_model``, noise-free), so it does not jump at each update.
"""

from __future__ import annotations

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.jit import contiguous
from fusion_arch.models.compass import CompassHeading
from fusion_arch.models.error_state import ErrorStateContext, VelocityDifference, YawRateDifference
from fusion_arch.nav.error_model import (
    N_NAV,
    apply_correction,
    step_jacobians,
    transition_arguments,
)
from fusion_arch.nav.navigation import NavTrajectory
from fusion_arch.schemes.base import Belief, Interval, Output
from fusion_arch.schemes.indirect import (
    CORRECTED_COLUMNS,
    INDIRECT_LOOP_HOOKS,
    PARAMETER_COLUMNS,
    IndirectScheme,
)


class IndirectFeedforward(IndirectScheme):
    """Error-state KF whose estimate is added to the uncorrected navigation output."""

    propagates_error_mean = True
    compiled_loop_kind = "indirect"
    compiled_loop_models = (VelocityDifference, YawRateDifference, CompassHeading)
    #: the compiled loop propagates δ̂ itself (x ← Φ x, the output's per-step errors)
    compiled_loop_propagates_error_mean = True

    def correct(
        self, belief: Belief, interval: Interval, context: ErrorStateContext, output: Output
    ) -> None:
        steps, trajectory = interval.steps, context.trajectory
        final = trajectory.final_state
        belief.extra["state"] = final
        poses = trajectory.states[..., :3] + _propagated_pose_errors(
            trajectory, belief.extra["error_before"], context.nominal_track_width_m
        )
        poses[..., 2] = wrap_angle(poses[..., 2])
        output.pose[:, steps] = poses
        output.pose[:, steps.stop - 1] = apply_correction(
            final, belief.extra["parameters"], belief.mean[:, CORRECTED_COLUMNS]
        )[0][:, :3]
        output.degraded[:, steps] = trajectory.degraded

    def output_parameters(self, belief: Belief) -> tuple[np.ndarray, np.ndarray]:
        parameters = belief.extra["parameters"] + belief.mean[:, PARAMETER_COLUMNS]
        return parameters, self.parameter_variances(belief)


def _propagated_pose_errors(
    trajectory: NavTrajectory,
    error: np.ndarray,
    nominal_track_width_m: float,
    compiled: bool = True,
) -> np.ndarray:
    """(K, J, 3) pose part of δ_j = A_j δ_{j−1} + B_j δp from δ_0 = ``error`` (K, 15).

    ``compiled``: one numba pass over the steps (:func:`fusion_arch.nav.compiled.
    propagated_errors`, the step Jacobians formed and used at once; it was ≈ 40 % of this
    scheme's time at K = 100, cProfile of ``paper_corridor`` at 10 Hz); else the numpy route
    below through (K, J, 5, 15) step Jacobians, its reference (equal to round-off,
    ``tests/nav/test_compiled_error_model.py``)."""
    if compiled:
        from fusion_arch.nav.compiled import propagated_errors  # numba: loaded on first use

        return propagated_errors(
            *transition_arguments(trajectory),
            contiguous(error[:, :N_NAV]),
            contiguous(error[:, PARAMETER_COLUMNS]),
        )
    jacobians = step_jacobians(trajectory, nominal_track_width_m)
    nav, drift = error[:, :N_NAV].copy(), error[:, PARAMETER_COLUMNS]
    coupling = np.einsum("kjnp,kp->kjn", jacobians.parameter_coupling, drift)
    out = np.empty((nav.shape[0], jacobians.steps, 3))
    for j in range(jacobians.steps):
        nav = np.einsum("kij,kj->ki", jacobians.nav_transition[:, j], nav) + coupling[:, j]
        out[:, j] = nav[:, :3]
    return out


#: the shared loop's hooks and this scheme's correction, which its compiled loop writes again
IndirectFeedforward.compiled_loop_hooks = (
    *INDIRECT_LOOP_HOOKS,
    (IndirectFeedforward, ("correct", "output_parameters")),
)
