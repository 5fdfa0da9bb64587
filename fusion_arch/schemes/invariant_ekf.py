r"""Right-invariant extended Kalman filter on SE(2) with feedback (Barrau & Bonnabel 2017).

References: A. Barrau, S. Bonnabel, "The invariant extended Kalman filter as a stable
observer", IEEE TAC 62(4), 2017; "Invariant Kalman filtering", Annu. Rev. Control Robot. Auton.
Syst. 1, 2018 (right-invariant errors, exponential retraction, "imperfect" IEKF with additive
bias states).

The navigation equations, block transitions and measurement models are those of the indirect
schemes (:mod:`fusion_arch.models.error_state`); only the coordinates of the navigation error
differ. With the planar extended pose X = (R(θ), p, v) (position p and INS velocity v in the
world frame), the right-invariant error X X̂⁻¹ = exp(ζ) has, to first order,

    ζ_θ = δθ,   ζ_p = δp − δθ·J p̂,   ζ_v = δv − δθ·J v̂,     J = [[0, −1], [1, 0]],

i.e. ζ = T(ŝ) δ with T = I + c e_θᵀ, c = (p̂_y, −p̂_x, 0, v̂_y, −v̂_x), T⁻¹ = I − c e_θᵀ; the ten
parameter errors stay additive. Hence, per block from t_s to t_f,

    Φ_ζ = T(ŝ_f) Φ_δ T(ŝ_s)⁻¹,   Q_ζ = T(ŝ_f) Q_δ T(ŝ_f)ᵀ,   H_ζ = H_δ T(ŝ_f)⁻¹.

Because a heading error rotates the navigation increments about the origin, the a e_θᵀ terms of
Φ_δ cancel against c_f − c_s: the pose part of Φ_ζ is the identity for body-frame inputs (the
log-linear property of group-affine dynamics), so its linearisation does not depend on the
trajectory estimate. The correction is the exponential retraction X ← exp(ζ̂) X̂:
θ ← θ̂ + ζ_θ, p ← R(ζ_θ) p̂ + V(ζ_θ) ζ_p, v ← R(ζ_θ) v̂ + V(ζ_θ) ζ_v with
V(φ) = [[sin φ/φ, −(1 − cos φ)/φ], [(1 − cos φ)/φ, sin φ/φ]], parameters additively, and ζ̂ is
reset to zero (feedback). The reported pose covariance is the additive one, T⁻¹ P_ζ T⁻ᵀ.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.jit import contiguous
from fusion_arch.log import SensorLog
from fusion_arch.models.base import MeasurementRows
from fusion_arch.models.error_state import ERROR_STATE, ErrorStateContext
from fusion_arch.nav.arc import rotate
from fusion_arch.nav.navigation import THETA, VX, VY, NavTrajectory, X, Y
from fusion_arch.nav.preintegration import NavInputs
from fusion_arch.schemes.base import Belief, FilteringScheme, Interval, Output
from fusion_arch.schemes.indirect import IndirectScheme
from fusion_arch.schemes.indirect_feedback import IndirectFeedback

_N = ERROR_STATE.size


def transform_column(state: np.ndarray) -> np.ndarray:
    """(K, n) c of T(ŝ) = I + c e_θᵀ from a navigation state (K, 5) (module docstring); c_θ = 0."""
    c = np.zeros((state.shape[0], _N))
    c[:, X], c[:, Y] = state[:, Y], -state[:, X]
    c[:, VX], c[:, VY] = state[:, VY], -state[:, VX]
    return c


def invariant_transform(state: np.ndarray, inverse: bool = False) -> np.ndarray:
    """(K, n, n) T(ŝ) (or T⁻¹) from a navigation state (K, 5) (module docstring), as a dense
    matrix: the reference of the structured products below."""
    c = transform_column(state)
    t = np.broadcast_to(np.eye(_N), (c.shape[0], _N, _N)).copy()
    t[:, :, THETA] += -c if inverse else c
    return t


# Products with T = I + c e_θᵀ (T⁻¹ = I − c e_θᵀ, as e_θᵀ c = 0) in O(n²) instead of the dense
# O(n³): T M adds c ⊗ (row θ of M); M T⁻¹ subtracts M c from column θ; M Tᵀ adds
# (column θ of M) ⊗ c. Equal to the dense products to round-off (tests/schemes/test_invariant_ekf.py).
def transform_left(c: np.ndarray, m: np.ndarray, inverse: bool = False) -> np.ndarray:
    """T M (or T⁻¹ M) for M (K, n, p)."""
    row = m[:, THETA, None, :]
    return m - c[:, :, None] * row if inverse else m + c[:, :, None] * row


def transform_right_inverse(m: np.ndarray, c: np.ndarray) -> np.ndarray:
    """M T⁻¹ for M (K, p, n)."""
    out = m.copy()
    out[..., THETA] -= np.einsum("kpn,kn->kp", m, c)
    return out


def transform_right_transpose(m: np.ndarray, c: np.ndarray) -> np.ndarray:
    """M Tᵀ for M (K, p, n)."""
    return m + m[:, :, THETA, None] * c[:, None, :]


def se2_left_jacobian(angle: np.ndarray) -> np.ndarray:
    """(K, 2, 2) V(φ) of the SE(2) exponential (series near φ = 0)."""
    small = np.abs(angle) < 1e-6
    safe = np.where(small, 1.0, angle)
    a = np.where(small, 1.0 - angle**2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, angle / 2.0, (1.0 - np.cos(safe)) / safe)
    return np.stack([np.stack([a, -b], axis=-1), np.stack([b, a], axis=-1)], axis=-2)


def retract(state: np.ndarray, zeta: np.ndarray, compiled: bool = True) -> np.ndarray:
    """exp(ζ) X̂ for the navigation part of ζ (K, 5): the corrected navigation state.
    ``compiled``: one numba call (:func:`fusion_arch.nav.compiled.se2_retract`); else the numpy
    route below, its reference (``tests/schemes/test_invariant_ekf.py``)."""
    if compiled:
        from fusion_arch.nav.compiled import se2_retract  # numba: loaded on first use

        return se2_retract(contiguous(state), contiguous(zeta))
    phi = zeta[:, THETA]
    v = se2_left_jacobian(phi)
    out = np.empty_like(state)
    out[:, :2] = rotate(phi, state[:, :2]) + np.einsum("kij,kj->ki", v, zeta[:, :2])
    out[:, THETA] = wrap_angle(state[:, THETA] + phi)
    out[:, VX:] = rotate(phi, state[:, VX:]) + np.einsum("kij,kj->ki", v, zeta[:, VX : VY + 1])
    return out


class InvariantEKF(IndirectFeedback):
    """Right-invariant error-state EKF on SE(2) with feedback and exponential retraction."""

    invariant_loop = True

    def start(self, log: SensorLog, inputs: NavInputs) -> Belief:
        """The additive initial covariance in invariant coordinates, T P₀ Tᵀ."""
        belief = super().start(log, inputs)
        c0 = transform_column(belief.extra["state"])
        belief.covariance = transform_right_transpose(transform_left(c0, belief.covariance), c0)
        belief.extra["transform_column"] = c0
        return belief

    def error_transition(
        self, belief: Belief, navigation: NavTrajectory
    ) -> tuple[np.ndarray, np.ndarray]:
        """Φ_ζ = T_f Φ_δ T_s⁻¹ and Q_ζ = T_f Q_δ T_fᵀ (module docstring)."""
        transition, process_noise = super().error_transition(belief, navigation)
        c_end = transform_column(navigation.final_state)
        c_start = transform_column(navigation.initial_state)
        belief.extra["transform_column"] = c_end
        return (
            transform_right_inverse(transform_left(c_end, transition), c_start),
            transform_right_transpose(transform_left(c_end, process_noise), c_end),
        )

    def filter_rows(self, belief: Belief, rows: MeasurementRows) -> MeasurementRows:
        """H_ζ = H_δ T⁻¹ (the models give H in the additive error δ)."""
        return replace(
            rows, jacobian=transform_right_inverse(rows.jacobian, belief.extra["transform_column"])
        )

    def retract(self, state: np.ndarray, error: np.ndarray) -> np.ndarray:
        """exp(ζ̂) X̂ (module docstring)."""
        return retract(state, error)

    def correct(
        self, belief: Belief, interval: Interval, context: ErrorStateContext, output: Output
    ) -> None:
        super().correct(belief, interval, context, output)
        belief.extra["transform_column"] = transform_column(belief.extra["state"])

    def output_pose_covariance(self, belief: Belief) -> np.ndarray:
        """The additive pose covariance T⁻¹ P_ζ T⁻ᵀ at the corrected state (its pose block)."""
        c, p = belief.extra["transform_column"], belief.covariance
        pose = ERROR_STATE.group("pose")
        # the pose rows of T⁻¹ P = P − c ⊗ (row θ of P), then their pose columns of (T⁻¹ P) T⁻ᵀ
        # with T⁻ᵀ = I − e_θ cᵀ: subtract (column θ) ⊗ c
        rows = p[:, pose, :] - c[:, pose, None] * p[:, None, THETA, :]
        return rows[:, :, pose] - rows[:, :, THETA, None] * c[:, None, pose]


#: the hooks the compiled loop (``invariant_loop``) writes again for this scheme
InvariantEKF.compiled_loop_hooks = (
    (IndirectScheme, ("navigate", "predict", "output_times")),
    (
        InvariantEKF,
        (
            "start",
            "error_transition",
            "filter_rows",
            "retract",
            "correct",
            "output_pose_covariance",
        ),
    ),
    (IndirectFeedback, ("output_parameters",)),
    (FilteringScheme, ("plan", "_update", "_gauss_markov_step", "finish")),
)
