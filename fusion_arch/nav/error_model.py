r"""Error-state model of the navigation equations for the indirect (feedback, feed-forward) schemes.

References: Nasir & Roth 2012 §2 (the sensor error models and the state-space form
ΔX(t+1) = A·ΔX(t) + w, ΔY = C·ΔX + v, eqs. 40–41); Maybeck 1979, *Stochastic Models, Estimation
and Control* vol. 1, ch. 6 (indirect / error-state filtering, linearised perturbation models);
Sasiadek & Hartana 2000 (the direct / indirect, feedback / feed-forward configurations).
The paper's printed matrices A_2, C_1..C_3 are garbled in the source text; everything below is
derived anew from the navigation equations of :mod:`fusion_arch.nav.navigation` and verified
against central finite differences in ``tests/nav``.

Error state (15)
----------------
δ = true − estimate = (δx, δy, δθ, δv_x, δv_y, δs_L, δs_R, δs_D, δs_g, δb_g, δs_ax, δb_ax, δs_ay,
δb_ay, δb_c): the navigation-state errors (world frame) followed by the ten parameter errors in
:data:`~fusion_arch.nav.parameters.PARAMETER_NAMES` order. "True" is the navigation run with the
true parameters on noise-free raw readings; "estimate" is the navigation run with the estimated
parameters p̂ on the measured raw readings r̃ = r + n. Paper map: ΔX ↔ δ; S_L, S_R, S_D, S_gz,
B_gz, S_ax, B_ax, S_ay, B_ay, B_c ↔ δs_L … δb_c; V_L, V_R ↔ raw wheel speeds r_L, r_R; Ω ↔ raw gyro
rate; Ax, Ay ↔ raw accelerations; L ↔ b_nom; ΔT ↔ the step length Δt; ω_e ↔ ω_enc with the sign
flipped (this project: ω = (v_R − v_L)/b, CCW positive). The paper's A = [A_1 A_2 A_3] is Φ_j
below (A_1 ↔ A_j, A_2 ↔ B_j, A_3 ↔ the identity parameter block); C = [C_1 C_2 C_3] are the
measurement rows H (C_1 ↔ the nav-state columns, C_2 ↔ the encoder-parameter columns, C_3 ↔ the
inertial / compass parameter columns).

Step transition
---------------
Write one nav step as s_j = f(s_{j−1}, q_j) with the corrected step quantities
q = (v_enc, ω_enc, Δθ_g, A_x, A_y) (see navigation), which are functions q(p, r) of the parameters
and the raw step integrals r = (r_L, r_R, G, ∫a_x, ∫a_y). To first order (small errors)

    δs_j = A_j δs_{j−1} + B_j δp − G_j n_j,     δp_j = δp_{j−1} + w_j,
    A_j = ∂f/∂s,   B_j = ∂f/∂q · ∂q/∂p,   G_j = ∂f/∂q · ∂q/∂r,

so Φ_j = [[A_j, B_j], [0, I₁₀]] and the noise input is [[G_j, 0], [0, I₁₀]] for the noise vector
(n_L, n_R, n_G, n_ax, n_ay, w_p) (the sign of n is immaterial for its covariance).

∂q/∂p (b = (1 + s_D)·b_nom): ∂v_enc/∂s_L = r_L/2, ∂v_enc/∂s_R = r_R/2; ∂ω_enc/∂s_L = −r_L/b,
∂ω_enc/∂s_R = r_R/b, ∂ω_enc/∂s_D = −ω_enc/(1 + s_D); ∂Δθ_g/∂s_g = G, ∂Δθ_g/∂b_g = Δt;
∂A_x/∂s_ax = ∫a_x, ∂A_x/∂b_ax = Δt; ∂A_y/∂s_ay = ∫a_y, ∂A_y/∂b_ay = Δt.
∂q/∂r: v_enc: ((1 + s_L)/2, (1 + s_R)/2); ω_enc: (−(1 + s_L)/b, (1 + s_R)/b); Δθ_g: 1 + s_g;
A_x: 1 + s_ax; A_y: 1 + s_ay.

∂f with c = sinc(Δθ/2), c' = dc/dΔθ = ½·sinc'(Δθ/2), φ = θ + Δθ/2, u = (cos φ, sin φ),
J = [[0, −1], [1, 0]], d = v·Δt, Δp = d·c·u, ΔV = c·R(φ)·A:

    ∂p'/∂θ = J Δp,        ∂p'/∂Δθ = d (c' u + ½ c J u),    ∂p'/∂v = Δt c u,
    ∂θ'/∂θ = 1,           ∂θ'/∂Δθ = 1,
    ∂v'/∂v_ins = I₂,      ∂v'/∂θ = J ΔV,      ∂v'/∂Δθ = c' R(φ) A + ½ J ΔV,    ∂v'/∂A = c R(φ),

with ∂Δθ/∂q = e_{Δθ_g} (gyro), Δt·e_{ω_enc} (gyro fallback), 0 (heading held), and
∂v/∂q = e_{v_enc}. Hence in the normal mode (all sensors available) A_j = I₅ + a_j e_θᵀ with
a_j = (−Δp_y, Δp_x, 0, −ΔV_y, ΔV_x) — a heading error rotates the position and velocity increments
— and the columns of B_j are

    δs_L: (½ r_L Δt c u, 0, 0₂)        δs_R: (½ r_R Δt c u, 0, 0₂)        δs_D: 0
    δs_g: G·(∂p'/∂Δθ, 1, ∂v'/∂Δθ)      δb_g: Δt·(∂p'/∂Δθ, 1, ∂v'/∂Δθ)
    δs_ax: (0₂, 0, c R(φ) e_x ∫a_x)     δb_ax: (0₂, 0, c R(φ) e_x Δt)     (δs_ay, δb_ay with e_y)
    δb_c: 0.

Degraded modes: encoders unavailable → v = v_insᵀ(cos θ, sin θ), so ∂v/∂v_ins = (cos θ, sin θ),
∂v/∂θ = −v_x sin θ + v_y cos θ (position rows gain v_ins and extra θ entries); accelerometer
unavailable → v' = v_enc (cos θ', sin θ') with θ' = θ + Δθ: ∂v'/∂θ = ∂v'/∂Δθ = v_enc J(cos θ',
sin θ'), ∂v'/∂v_enc = (cos θ', sin θ'), ∂v'/∂v_ins = 0; both unavailable → v' = v_ins.

Block accumulation. A product of matrices [[A, B], [0, I]] keeps that form, so the suffix
products Φ_{J←j} = Φ_J ⋯ Φ_{j+1} = [[S_A, S_B], [0, I]] follow backwards from S_A = I, S_B = 0 by
S_B ← S_B + S_A B_j, S_A ← S_A A_j (5×5 and 5×10 products only), and Φ = Φ_{J←0}. With the step
noise Q_j = blockdiag(Qn_j, Qp_j), Qn_j = G_j Σ_j G_jᵀ and Qp_j diagonal,
Q_d = Σ_j Φ_{J←j} Q_j Φ_{J←j}ᵀ has the blocks
nn: Σ_j (S_A G_j Σ_j G_jᵀ S_Aᵀ + S_B Qp_j S_Bᵀ), np: Σ_j S_B Qp_j, pp: Σ_j Qp_j.
Noise per step (:class:`ErrorStateNoise`): var n_L = var n_R = σ_enc² (per-sample mean-speed
noise); var n_G = N_g²·Δt and var n_a = N_a²·Δt (white rate / acceleration noise of density N,
integrated over the step); parameter random walk var w_p = q_p²·Δt. The noise of a gyro or
accelerometer sample that straddles two nav steps is correlated between them; that correlation is
neglected.

Measurements (at t_f, the end of the block's last step J)
---------------------------------------------------------
Each measured difference z is computed from the estimated quantities, z = h(ŝ_J, p̂); with true
values it is 0 + noise, so z ≈ −(∂h/∂(ŝ, p̂))·(estimate − true) = H δ + v with
H = −∂h/∂(ŝ_J, p̂). In the filter, z is the innovation (the prediction H δ̂ is 0 after feedback).

(i) Velocity, encoders vs accelerometers (paper eqs. 11–12 vs 23–24). The encoder speed v_J is the
mean over step J, i.e. the speed at its midpoint; the INS velocity is taken back to the midpoint
by removing the increment of the second half-step (constant body acceleration and turn rate):

    z_v = v_ins(τ_J) − ½ s₄ R(θ_J − Δθ_J/4) A_J − v_J u_m,   s₄ = sinc(Δθ_J/4),
    u_m = (cos θ_m, sin θ_m), θ_m = θ_J − Δθ_J/2,

(exact for constant acceleration along a line and for constant-speed arcs; the plain
v_ins(τ_J) − v_J(cos θ_J, sin θ_J) has an a·Δt/2 bias under acceleration). With h₂ = ½ s₄ R A_J:
∂z/∂v_ins = I₂, ∂z/∂θ = −J (h₂ + v_J u_m), ∂z/∂v_J = −u_m, ∂z/∂A = −½ s₄ R,
∂z/∂Δθ_J = −⅛ sinc'(Δθ_J/4) R A_J + ⅛ s₄ J R A_J + ½ v_J J u_m; H = −∂z/∂(s, q)·[I, ∂q/∂p]
(parameter columns through v_J: δs_L, δs_R; through Δθ_J: δs_g, δb_g, or the encoder parameters in
the gyro fallback; through A_J: δs_ax, δb_ax, δs_ay, δb_ay). Valid where the encoders and the
accelerometer are available on step J. Linearisation point (what the schemes use,
``linearisation="prediction"``): the navigation point z is computed at, with the wheel speeds in H
(the s_L, s_R columns ½ r u_m and v_J in ∂z/∂θ, ∂z/∂Δθ) those the navigation predicts,
r̂ = ((v_ins(τ_J) − h₂)ᵀu_m ∓ ω̂ b/2)/(1 + s), ω̂ = Δθ_J/Δt_J, not the measured ones: measured
speeds put the encoder noise of z into H as well, E[H z] ≠ 0, and the update then biases the
(unobservable) common scale of wheels and accelerometer (see :func:`velocity_difference`).

(ii) Angular rate, encoders vs gyro (paper eq. 13 vs 32), over the block steps S where both are
available, ΔT = Σ_S Δt_j:

    z_ω = (Σ_S ω_enc,j Δt_j − Σ_S Δθ_g,j) / ΔT,
    H_ω = [δs_L: Σ r_L Δt/(b ΔT),  δs_R: −Σ r_R Δt/(b ΔT),  δs_D: Σ ω_enc Δt/((1 + s_D) ΔT),
           δs_g: Σ G/ΔT,  δb_g: 1],   zeros elsewhere (it depends on parameter errors only).

Linearisation point (what the schemes use): H_ω on readings predicted without this block's
encoders or gyro (:func:`predicted_rate_readings`): r̂_L,R = (v̂ ∓ ω̂ b/2)/(1 + s_L,R) and
Ĝ = (ω̂ − b_g)Δt/(1 + s_g) with v̂ from the INS and ω̂ the low-passed gyro rate of earlier blocks
(so ω_enc → ω̂ in the δs_D column and G → Ĝ in the δs_g column). Both the encoder and the gyro
noise of the block are in z, so H must hold neither (see :func:`angular_rate_difference`).

(iii) Compass (paper eq. 38). Compass sample at t_c (latency-corrected) in step i of the block,
α = (t_c − τ_{i−1})/Δt_i, corrected heading ψ = ψ_raw + b̂_c (bias only). The nav heading at t_c
is interpolated in its step and written relative to the state at t_f:
θ(t_c) = θ_J − Σ_{l>i} Δθ_l − (1 − α) Δθ_i (heading increments do not depend on the nav state), so

    z_c = wrap(ψ_raw + b̂_c − θ̂(t_c)),    H_c = e_θ − e_{b_c} − Σ_l w_l ∂Δθ_l/∂p,

w_l = 1 (l > i), 1 − α (l = i), 0 (l < i). With the gyro available this is
δθ(t_c) − δb_c, δθ(t_c) = δθ(t_f) − G(t_c, t_f) δs_g − (t_f − t_c) δb_g, G(t_c, t_f) the raw gyro
integral from t_c to t_f (the process noise between t_c and t_f is neglected).

Feedback. The estimated error corrects the estimate, true ≈ estimate + δ̂
(:func:`apply_correction`; heading wrapped); the inverse is :func:`error_between`
(δ = true − estimate). Feedback scheme: correct nav state and parameters, then reset δ̂ = 0
(P unchanged). Feed-forward scheme: only the output is corrected, δ̂ is propagated with Φ.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.jit import contiguous
from fusion_arch.nav import parameters as P
from fusion_arch.nav.arc import (
    arc_displacement_jacobian,
    perpendicular,
    rotate,
    sinc,
    sinc_derivative,
    unit,
)
from fusion_arch.nav.navigation import (
    HEADING_ENCODERS,
    HEADING_GYRO,
    INS_ACCELEROMETER,
    INS_ENCODERS,
    SPEED_INS,
    THETA,
    VX,
    NavTrajectory,
    StepIncrements,
    check_state,
    step_increments,
)
from fusion_arch.nav.preintegration import NavInputs

#: Names of the 15 error-state components, in order.
ERROR_STATE_NAMES: tuple[str, ...] = (
    "dx",
    "dy",
    "dtheta",
    "dv_ins_x",
    "dv_ins_y",
    *(f"d{name}" for name in P.PARAMETER_NAMES),
)
N_ERROR_STATES = 15
N_NAV = 5
#: Names of the 15 white-noise inputs (columns of the noise input matrix), in order.
NOISE_NAMES: tuple[str, ...] = (
    "encoder_left",
    "encoder_right",
    "gyro",
    "accel_x",
    "accel_y",
    *(f"random_walk_{name}" for name in P.PARAMETER_NAMES),
)
#: Index of the corrected step quantities q = (v_enc, ω_enc, Δθ_g, A_x, A_y).
Q_SPEED, Q_RATE, Q_GYRO, Q_ACC_X, Q_ACC_Y = range(5)
_PARAM = slice(N_NAV, N_ERROR_STATES)
_DIAGONAL = np.arange(N_NAV)


@dataclass(frozen=True)
class ErrorStateNoise:
    """White-noise strengths of the error-state model (scalars, same for every run).

    ``encoder_speed_std`` [m/s]: std of each wheel's raw mean speed per encoder sample;
    ``gyro_noise_density`` [rad/s/√Hz] (angle random walk); ``accel_noise_density`` [m/s²/√Hz]
    (velocity random walk); ``parameter_random_walk`` (10,) [unit/√s] random-walk densities of
    the parameters in PARAMETER_NAMES order (e.g. gyro / accelerometer bias instability).
    """

    encoder_speed_std: float = 0.0
    gyro_noise_density: float = 0.0
    accel_noise_density: float = 0.0
    parameter_random_walk: np.ndarray = field(default_factory=lambda: np.zeros(P.N_PARAMETERS))

    def __post_init__(self) -> None:
        walk = np.asarray(self.parameter_random_walk, dtype=np.float64)
        if walk.shape != (P.N_PARAMETERS,):
            raise ValueError(
                f"parameter_random_walk must have shape ({P.N_PARAMETERS},) in the order "
                f"{P.PARAMETER_NAMES}, got {walk.shape}"
            )
        values = [self.encoder_speed_std, self.gyro_noise_density, self.accel_noise_density]
        if min(values) < 0 or np.any(walk < 0):
            raise ValueError("noise strengths must be non-negative")
        object.__setattr__(self, "parameter_random_walk", walk)

    @classmethod
    def from_random_walks(
        cls,
        encoder_speed_std: float = 0.0,
        gyro_noise_density: float = 0.0,
        accel_noise_density: float = 0.0,
        **random_walk: float,
    ) -> ErrorStateNoise:
        """Build with parameter random walks by name, e.g. ``b_gyro=1e-5``."""
        walk = P.parameters_from_dict(random_walk, runs=1)[0]
        return cls(encoder_speed_std, gyro_noise_density, accel_noise_density, walk)

    def step_variances(self, dt: np.ndarray) -> np.ndarray:
        """(J, 15) variances of the noise vector (NOISE_NAMES) over steps of length dt (J,)."""
        dt = np.asarray(dt, dtype=np.float64)
        out = np.empty((dt.size, N_ERROR_STATES))
        out[:, 0:2] = self.encoder_speed_std**2
        out[:, 2] = self.gyro_noise_density**2 * dt
        out[:, 3:5] = self.accel_noise_density**2 * dt[:, None]
        out[:, _PARAM] = self.parameter_random_walk[None, :] ** 2 * dt[:, None]
        return out


@dataclass(frozen=True)
class IncrementChain:
    """Chain rule through the corrected step quantities q = (v_enc, ω_enc, Δθ_g, A_x, A_y).

    Holds ∂q/∂p and ∂q/∂r of every step of ``inputs`` in sparse form (see module doc) and maps a
    partial ∂z/∂q of shape (K, J, ..., 5) to ∂z/∂p (K, J, ..., 10) or ∂z/∂r (K, J, ..., 5), with
    r = (r_L, r_R, G, ∫a_x, ∫a_y).
    """

    inputs: NavInputs
    parameters: np.ndarray
    increments: StepIncrements

    def _expand(self, value: np.ndarray, dq: np.ndarray) -> np.ndarray:
        # (K or 1, J) → (K or 1, J, 1, …): broadcasts against dq[..., i] like the full array
        value = np.asarray(value)
        extra = dq.ndim - 3
        return value if extra == 0 else value.reshape(value.shape + (1,) * extra)

    def wrt_parameters(self, dq: np.ndarray) -> np.ndarray:
        """∂z/∂p = ∂z/∂q · ∂q/∂p."""
        inputs, p, e = self.inputs, self.parameters, lambda v: self._expand(v, dq)
        track = self.increments.track_width[:, None]
        f_speed, f_rate, f_gyro = dq[..., Q_SPEED], dq[..., Q_RATE], dq[..., Q_GYRO]
        f_ax, f_ay = dq[..., Q_ACC_X], dq[..., Q_ACC_Y]
        dt = inputs.dt[None, :]
        out = np.zeros((*dq.shape[:-1], P.N_PARAMETERS))
        out[..., P.S_LEFT] = f_speed * e(0.5 * inputs.encoder_left) - f_rate * e(
            inputs.encoder_left / track
        )
        out[..., P.S_RIGHT] = f_speed * e(0.5 * inputs.encoder_right) + f_rate * e(
            inputs.encoder_right / track
        )
        out[..., P.S_TRACK] = -f_rate * e(
            self.increments.encoder_rate / (1.0 + p[:, P.S_TRACK, None])
        )
        out[..., P.S_GYRO] = f_gyro * e(inputs.gyro_integral)
        out[..., P.B_GYRO] = f_gyro * e(dt)
        out[..., P.S_ACC_X] = f_ax * e(inputs.accel_x_integral)
        out[..., P.B_ACC_X] = f_ax * e(dt)
        out[..., P.S_ACC_Y] = f_ay * e(inputs.accel_y_integral)
        out[..., P.B_ACC_Y] = f_ay * e(dt)
        return out

    def wrt_raw(self, dq: np.ndarray) -> np.ndarray:
        """∂z/∂r = ∂z/∂q · ∂q/∂r."""
        p, e = self.parameters, lambda v: self._expand(v, dq)
        one = lambda i: e(1.0 + p[:, i, None])  # noqa: E731
        track = e(self.increments.track_width[:, None])
        f_speed, f_rate = dq[..., Q_SPEED], dq[..., Q_RATE]
        out = np.empty(dq.shape)
        out[..., 0] = (0.5 * f_speed - f_rate / track) * one(P.S_LEFT)
        out[..., 1] = (0.5 * f_speed + f_rate / track) * one(P.S_RIGHT)
        out[..., 2] = dq[..., Q_GYRO] * one(P.S_GYRO)
        out[..., 3] = dq[..., Q_ACC_X] * one(P.S_ACC_X)
        out[..., 4] = dq[..., Q_ACC_Y] * one(P.S_ACC_Y)
        return out

    @property
    def turn_wrt_increments(self) -> np.ndarray:
        """(K, J, 5) ∂Δθ/∂q: e_Δθg (gyro), Δt·e_ω (encoder fallback), 0 (held)."""
        source = self.increments.heading_source
        out = np.zeros((*source.shape, 5))
        out[..., Q_GYRO] = source == HEADING_GYRO
        out[..., Q_RATE] = np.where(source == HEADING_ENCODERS, self.inputs.dt[None, :], 0.0)
        return out

    @property
    def turn_wrt_parameters(self) -> np.ndarray:
        """(K, J, 10) ∂Δθ_j/∂p: how each step's heading increment depends on the parameters."""
        return self.wrt_parameters(self.turn_wrt_increments)


def increment_chain(
    inputs: NavInputs,
    parameters: np.ndarray,
    increments: StepIncrements | None = None,
    nominal_track_width_m: float | None = None,
) -> IncrementChain:
    """The :class:`IncrementChain` of ``inputs`` with ``parameters`` (K, 10)."""
    p = P.check_parameters(parameters, inputs.runs)
    inc = step_increments(inputs, p, nominal_track_width_m) if increments is None else increments
    return IncrementChain(inputs=inputs, parameters=p, increments=inc)


@dataclass(frozen=True)
class StepJacobians:
    """Per-step error dynamics: δs_j = A_j δs_{j−1} + B_j δp − G_j n_j (see module doc).

    ``nav_transition`` A (K, J, 5, 5), ``parameter_coupling`` B (K, J, 5, 10),
    ``sensor_noise_input`` G (K, J, 5, 5) for (n_L, n_R, n_G, n_ax, n_ay), ``dt`` (J,).
    """

    nav_transition: np.ndarray
    parameter_coupling: np.ndarray
    sensor_noise_input: np.ndarray
    dt: np.ndarray

    @property
    def steps(self) -> int:
        return int(self.dt.size)

    def transition_matrices(self) -> np.ndarray:
        """(K, J, 15, 15) the full Φ_j = [[A_j, B_j], [0, I]]."""
        k, j = self.nav_transition.shape[:2]
        phi = np.zeros((k, j, N_ERROR_STATES, N_ERROR_STATES))
        phi[..., :N_NAV, :N_NAV] = self.nav_transition
        phi[..., :N_NAV, _PARAM] = self.parameter_coupling
        phi[..., _PARAM, _PARAM] = np.eye(P.N_PARAMETERS)
        return phi

    def noise_input_matrices(self) -> np.ndarray:
        """(K, J, 15, 15) the full noise input [[G_j, 0], [0, I]] for NOISE_NAMES."""
        k, j = self.nav_transition.shape[:2]
        g = np.zeros((k, j, N_ERROR_STATES, N_ERROR_STATES))
        g[..., :N_NAV, :N_NAV] = self.sensor_noise_input
        g[..., _PARAM, _PARAM] = np.eye(P.N_PARAMETERS)
        return g


@dataclass(frozen=True)
class BlockTransition:
    """Discrete error model over a block: δ(t_f) = Φ δ(t_start) + w, cov w = Q_d.

    ``transition`` Φ (K, 15, 15), ``process_noise`` Q_d (K, 15, 15).
    """

    transition: np.ndarray
    process_noise: np.ndarray


@dataclass(frozen=True)
class ErrorMeasurement:
    """Measured differences of the indirect filter: z = H δ + v.

    ``difference`` z (K, m), ``jacobian`` H (K, m, 15), ``valid`` (K, m) bool (invalid rows are
    0 in z and H), ``names`` (m,), ``times`` (m,) the time each row refers to [s].
    """

    difference: np.ndarray
    jacobian: np.ndarray
    valid: np.ndarray
    names: tuple[str, ...]
    times: np.ndarray


def _outer(column: np.ndarray, row: np.ndarray) -> np.ndarray:
    return column[..., :, None] * row[..., None, :]


def step_jacobians(
    trajectory: NavTrajectory, nominal_track_width_m: float | None = None
) -> StepJacobians:
    """A_j, B_j, G_j of every step of a :class:`NavTrajectory`, vectorised over (K, J)."""
    inputs, inc = trajectory.inputs, trajectory.increments
    chain = increment_chain(inputs, trajectory.parameters, inc, nominal_track_width_m)
    before = trajectory.previous_states
    theta = before[..., THETA]
    dt = inputs.dt[None, :]
    turn = inc.heading_increment
    k, j = turn.shape
    gyro_turn = (inc.heading_source == HEADING_GYRO).astype(np.float64)  # ∂Δθ/∂Δθ_g
    rate_turn = np.where(inc.heading_source == HEADING_ENCODERS, dt, 0.0)  # ∂Δθ/∂ω_enc
    fs = np.zeros((k, j, N_NAV, N_NAV))
    fs[..., _DIAGONAL, _DIAGONAL] = 1.0
    fq = np.zeros((k, j, N_NAV, 5))

    # position rows; the speed is v_enc, or v_insᵀ(cos θ, sin θ) without encoders
    from_ins = (inc.speed_source == SPEED_INS)[..., None]
    ins_dir = np.where(from_ins, unit(theta), 0.0)
    speed_theta = np.sum(before[..., VX:] * perpendicular(ins_dir), axis=-1)
    d_dist, d_heading, d_turn = arc_displacement_jacobian(trajectory.speed * dt, theta, turn)
    d_speed = d_dist * dt[..., None]
    fs[..., :2, THETA] += d_heading + d_speed * speed_theta[..., None]
    fs[..., :2, VX:] = d_speed[..., :, None] * ins_dir[..., None, :]
    fq[..., :2, Q_SPEED] = np.where(from_ins, 0.0, d_speed)
    fq[..., :2, Q_GYRO] = d_turn * gyro_turn[..., None]
    fq[..., :2, Q_RATE] = d_turn * rate_turn[..., None]
    fq[..., THETA, Q_GYRO] = gyro_turn
    fq[..., THETA, Q_RATE] = rate_turn

    # INS velocity rows: integrated (accelerometer), slaved to the encoders, or held
    half = 0.5 * turn
    c = sinc(half)[..., None]
    mid_dir = unit(theta + half)
    rotated = rotate(theta + half, inc.accel_increment)  # R(φ) A
    increment = c * rotated
    after_dir = unit(theta + turn)
    slaved_turn = inc.encoder_speed[..., None] * perpendicular(after_dir)
    accel_mode = (inc.ins_source == INS_ACCELEROMETER)[..., None]
    slaved_mode = (inc.ins_source == INS_ENCODERS)[..., None]
    accel_turn = 0.5 * sinc_derivative(half)[..., None] * rotated + 0.5 * perpendicular(increment)
    d_turn_v = np.where(accel_mode, accel_turn, np.where(slaved_mode, slaved_turn, 0.0))
    fs[..., VX:, VX:] *= np.where(slaved_mode, 0.0, 1.0)[..., None]
    fs[..., VX:, THETA] = np.where(
        accel_mode, perpendicular(increment), np.where(slaved_mode, slaved_turn, 0.0)
    )
    fq[..., VX:, Q_GYRO] = d_turn_v * gyro_turn[..., None]
    fq[..., VX:, Q_RATE] = d_turn_v * rate_turn[..., None]
    fq[..., VX:, Q_ACC_X] = np.where(accel_mode, c * mid_dir, 0.0)  # c R(φ) e_x
    fq[..., VX:, Q_ACC_Y] = np.where(accel_mode, c * perpendicular(mid_dir), 0.0)  # c R(φ) e_y
    fq[..., VX:, Q_SPEED] = np.where(slaved_mode, after_dir, 0.0)

    return StepJacobians(
        nav_transition=fs,
        parameter_coupling=chain.wrt_parameters(fq),
        sensor_noise_input=chain.wrt_raw(fq),
        dt=np.asarray(inputs.dt, dtype=np.float64),
    )


def _sum_outer(factors: np.ndarray) -> np.ndarray:
    """Σ_n F_n F_nᵀ for factors (K, N, 5, m) → (K, 5, 5), as one matrix product."""
    k, n, rows, cols = factors.shape
    flat = np.ascontiguousarray(factors.transpose(0, 2, 1, 3)).reshape(k, rows, n * cols)
    return flat @ flat.transpose(0, 2, 1)


def accumulate(
    jacobians: StepJacobians, noise: ErrorStateNoise, chunk: int = 32
) -> BlockTransition:
    """Φ = Φ_J ⋯ Φ_1 and Q_d = Σ_j Φ_{J←j} G_j Q_j G_jᵀ Φ_{J←j}ᵀ using the block structure.

    Runs backwards over the steps keeping only the suffix products Φ_{J←j} = [[S_A, S_B], [0, I]]
    (S_B ← S_B + S_A B_j, S_A ← S_A A_j: two small products per step); the noise terms
    S_A G_j Σ_j G_jᵀ S_Aᵀ + S_B Qp_j S_Bᵀ, S_B Qp_j and Qp_j are summed per chunk of steps as one
    matrix product each (the parameter block is Σ_j Qp_j, diagonal).
    """
    a_steps, b_steps = jacobians.nav_transition, jacobians.parameter_coupling
    variances = noise.step_variances(jacobians.dt)
    sigma = np.sqrt(variances[:, :N_NAV])
    walk = variances[:, _PARAM]
    walking = np.any(walk > 0, axis=0)
    k, steps = a_steps.shape[:2]
    s_a = np.zeros((k, N_NAV, N_NAV))
    s_a[:, _DIAGONAL, _DIAGONAL] = 1.0
    s_b = np.zeros((k, N_NAV, P.N_PARAMETERS))
    q_nn = np.zeros((k, N_NAV, N_NAV))
    q_np = np.zeros((k, N_NAV, P.N_PARAMETERS))
    for stop in range(steps, 0, -chunk):
        start = max(0, stop - chunk)
        suffix_a = np.empty((k, stop - start, N_NAV, N_NAV))
        suffix_b = np.empty((k, stop - start, N_NAV, P.N_PARAMETERS))
        for j in range(stop - 1, start - 1, -1):
            suffix_a[:, j - start] = s_a
            suffix_b[:, j - start] = s_b
            s_b = s_b + s_a @ b_steps[:, j]
            s_a = s_a @ a_steps[:, j]
        noise_in = jacobians.sensor_noise_input[:, start:stop] * sigma[None, start:stop, None, :]
        q_nn += _sum_outer(suffix_a @ noise_in)
        if walking.any():  # only the parameters with a random walk contribute
            w = walk[None, start:stop, None, walking]
            q_nn += _sum_outer(suffix_b[..., walking] * np.sqrt(w))
            q_np[..., walking] += np.sum(suffix_b[..., walking] * w, axis=1)
    phi = np.zeros((k, N_ERROR_STATES, N_ERROR_STATES))
    phi[:, :N_NAV, :N_NAV] = s_a
    phi[:, :N_NAV, _PARAM] = s_b
    phi[:, _PARAM, _PARAM] = np.eye(P.N_PARAMETERS)
    q = np.zeros((k, N_ERROR_STATES, N_ERROR_STATES))
    q[:, :N_NAV, :N_NAV] = 0.5 * (q_nn + q_nn.transpose(0, 2, 1))
    q[:, :N_NAV, _PARAM] = q_np
    q[:, _PARAM, :N_NAV] = q_np.transpose(0, 2, 1)
    q[:, _PARAM, _PARAM] = np.diag(np.sum(walk, axis=0))
    return BlockTransition(transition=phi, process_noise=q)


def block_error_model(trajectory: NavTrajectory, noise: ErrorStateNoise) -> BlockTransition:
    """Φ and Q_d of the block a :func:`~fusion_arch.nav.navigation.propagate` call ran.

    Computed by the compiled loop :func:`fusion_arch.nav.compiled.block_transition`; the numpy
    route ``accumulate(step_jacobians(trajectory), noise)`` is its reference (equal to round-off,
    ``tests/nav/test_compiled_error_model.py``). The trajectory's increments hold the track
    width."""
    from fusion_arch.nav.compiled import block_transition  # numba: loaded on first use

    variances = noise.step_variances(trajectory.inputs.dt)
    phi, q = block_transition(
        *transition_arguments(trajectory),
        contiguous(np.sqrt(variances[:, :N_NAV])),
        contiguous(variances[:, _PARAM]),
    )
    return BlockTransition(transition=phi, process_noise=q)


def transition_arguments(trajectory: NavTrajectory) -> tuple[np.ndarray, ...]:
    """The trajectory's arguments of :func:`fusion_arch.nav.compiled.block_transition` (all
    but the step noise), in its layout."""
    inputs, inc = trajectory.inputs, trajectory.increments
    return (
        contiguous(trajectory.previous_states),
        contiguous(trajectory.speed),
        contiguous(inputs.dt),
        contiguous(inc.heading_increment),
        contiguous(inc.heading_source, np.int8),
        contiguous(inc.speed_source, np.int8),
        contiguous(inc.ins_source, np.int8),
        contiguous(inc.encoder_speed),
        contiguous(inc.encoder_rate),
        contiguous(inc.accel_increment),
        trajectory.raw,
        contiguous(trajectory.parameters),
        contiguous(inc.track_width),
    )


#: Linearisation points of :func:`velocity_difference`'s Jacobian (see there).
VELOCITY_LINEARISATIONS: tuple[str, ...] = ("prediction", "measurement")


def encoder_readings_from_ins(
    state: np.ndarray,
    parameters: np.ndarray,
    step: NavInputs,
    nominal_track_width_m: float | None = None,
    increments: StepIncrements | None = None,
) -> NavInputs:
    """The one-step ``step`` with its raw wheel speeds replaced by those the navigation predicts.

    Predicted mean speed v̂ = (v_ins(τ_J) − h₂)ᵀu_m (the INS velocity taken back to the step
    midpoint, along the heading; h₂ as in :func:`velocity_difference`), predicted turn rate
    ω̂ = Δθ_J/Δt_J (the heading increment the navigation used: gyro, or encoders in the gyro
    fallback), and r̂_L = (v̂ − ω̂ b/2)/(1 + s_L), r̂_R = (v̂ + ω̂ b/2)/(1 + s_R): the raw readings
    for which the along-track velocity difference vanishes and the turn is unchanged.
    """
    if step.steps != 1:
        raise ValueError(
            f"encoder_readings_from_ins takes a one-step NavInputs, got {step.steps} steps"
        )
    s = check_state(state, step.runs)
    p = P.check_parameters(parameters, step.runs)
    inc = step_increments(step, p, nominal_track_width_m) if increments is None else increments
    theta, turn = s[:, THETA], inc.heading_increment[:, 0]
    half = 0.5 * sinc(0.25 * turn)[:, None] * rotate(theta - 0.25 * turn, inc.accel_increment[:, 0])
    speed = np.sum((s[:, VX:] - half) * unit(theta - 0.5 * turn), axis=-1)
    half_difference = 0.5 * turn / float(step.dt[0]) * inc.track_width
    left = (speed - half_difference) / (1.0 + p[:, P.S_LEFT])
    right = (speed + half_difference) / (1.0 + p[:, P.S_RIGHT])
    return step.unchecked_copy(encoder_left=left[:, None], encoder_right=right[:, None])


def velocity_difference(
    state: np.ndarray,
    parameters: np.ndarray,
    block: NavInputs,
    nominal_track_width_m: float | None = None,
    linearisation: str = "prediction",
    at: tuple[np.ndarray, np.ndarray] | None = None,
) -> ErrorMeasurement:
    """(i) z_v: INS minus encoder world velocity at the midpoint of the block's last step.

    z always uses the measured readings at the navigation point (``state``, ``parameters``).
    Where H is evaluated (``linearisation``):

    * "prediction" (what the schemes use): at the linearisation point ``at`` = (state,
      parameters) — default the navigation point itself; the feed-forward filter passes the
      corrected estimate navigation + δ̂, since its own navigation drifts — with the last step's
      wheel speeds replaced by those the INS predicts there (:func:`encoder_readings_from_ins`).
      They hold no encoder noise of the sample z holds, so E[H v] = 0.
    * "measurement": at the measured readings, H = −∂z/∂(s, p) exactly — the derivation's check
      (tests), not a filter's choice: the wheel-scale columns H_{s_L,s_R} = ½ r u_m then carry
      the encoder noise n that also enters z = … − ½(n_L + n_R) u_m, E[H z] ≠ 0, and every update
      pushes the scale estimates down by about P σ²/(2S); the common scale of wheels and
      accelerometer (unobservable from z_v) integrates it (−2 % after 80 s of UMBmark with
      0.2 mm encoder ticks).
    """
    if linearisation not in VELOCITY_LINEARISATIONS:
        raise ValueError(
            f"linearisation must be one of {VELOCITY_LINEARISATIONS}, got {linearisation!r}"
        )
    s = check_state(state, block.runs)
    last = block.step(block.steps - 1)
    chain = increment_chain(last, parameters, None, nominal_track_width_m)
    z = _velocity_residual(s, parameters, last, nominal_track_width_m, chain)
    if linearisation == "measurement":
        h = _velocity_jacobian(s, parameters, last, nominal_track_width_m, chain)
    else:
        lin_state, lin_parameters = (s, parameters) if at is None else at
        # the measured step's increments serve again when H is taken at the same parameters
        same = lin_parameters is parameters
        predicted = encoder_readings_from_ins(
            lin_state,
            lin_parameters,
            last,
            nominal_track_width_m,
            increments=chain.increments if same else None,
        )
        h = _velocity_jacobian(lin_state, lin_parameters, predicted, nominal_track_width_m)
    valid = (block.encoder_available[:, -1] & block.accel_available[:, -1])[:, None]
    valid = np.repeat(valid, 2, axis=1)
    mid_time = float(block.time[-1] - 0.5 * block.dt[-1])
    return ErrorMeasurement(
        difference=np.where(valid, z, 0.0),
        jacobian=np.where(valid[..., None], h, 0.0),
        valid=valid,
        names=("velocity_x", "velocity_y"),
        times=np.full(2, mid_time),
    )


def predicted_velocity_difference(
    state: np.ndarray,
    parameters: np.ndarray,
    block: NavInputs,
    nominal_track_width_m: float | None = None,
    at: tuple[np.ndarray, np.ndarray] | None = None,
    raw: np.ndarray | None = None,
) -> ErrorMeasurement:
    """:func:`velocity_difference` with linearisation "prediction" (what the schemes use) in one
    compiled call (:func:`fusion_arch.nav.compiled.velocity_rows`); the numpy route is its
    reference (equal to round-off, ``tests/nav/test_compiled_rows.py``, every sensor dropout).
    ``raw``: the block's :meth:`~fusion_arch.nav.preintegration.NavInputs.raw_integrals` if
    already formed."""
    from fusion_arch.nav.compiled import velocity_rows  # numba: loaded on first use

    s = check_state(state, block.runs)
    p = P.check_parameters(parameters, block.runs)
    lin_state, lin_parameters = (s, p) if at is None else at
    j = block.steps - 1
    raw = np.ascontiguousarray((block.raw_integrals() if raw is None else raw)[:, j])
    available = np.stack(
        [block.encoder_available[:, j], block.gyro_available[:, j], block.accel_available[:, j]],
        axis=1,
    ).astype(np.bool_, copy=False)
    b_nom = block.nominal_track_width_m if nominal_track_width_m is None else nominal_track_width_m
    z, h, valid = velocity_rows(
        contiguous(s),
        contiguous(p),
        contiguous(check_state(lin_state, block.runs)),
        contiguous(P.check_parameters(lin_parameters, block.runs)),
        raw,
        available,
        float(block.dt[j]),
        float(b_nom),
    )
    mid_time = float(block.time[-1] - 0.5 * block.dt[-1])
    return ErrorMeasurement(
        difference=z,
        jacobian=h,
        valid=valid,
        names=("velocity_x", "velocity_y"),
        times=np.full(2, mid_time),
    )


def _velocity_terms(
    state: np.ndarray,
    parameters: np.ndarray,
    step: NavInputs,
    b_nom,
    chain: IncrementChain | None = None,
):
    if chain is None:
        chain = increment_chain(step, parameters, None, b_nom)
    inc = chain.increments
    theta = state[:, THETA]
    turn = inc.heading_increment[:, 0]
    rotated = rotate(theta - 0.25 * turn, inc.accel_increment[:, 0])  # R(θ_J − Δθ/4) A
    half = 0.5 * sinc(0.25 * turn)[:, None] * rotated
    return chain, theta, turn, rotated, half, unit(theta - 0.5 * turn)


def _velocity_residual(state, parameters, step: NavInputs, b_nom, chain=None) -> np.ndarray:
    """z_v = v_ins(τ_J) − ½ s₄ R(θ_J − Δθ_J/4) A_J − v_J u_m of a one-step block (K, 2)."""
    chain, _, _, _, half, u_mid = _velocity_terms(state, parameters, step, b_nom, chain)
    return state[:, VX:] - half - chain.increments.encoder_speed[:, 0, None] * u_mid


def _velocity_jacobian(state, parameters, step: NavInputs, b_nom, chain=None) -> np.ndarray:
    """H = −∂z_v/∂(s, p) (K, 2, 15) at ``state``, ``parameters`` and the step's readings."""
    chain, theta, turn, rotated, half, u_mid = _velocity_terms(
        state, parameters, step, b_nom, chain
    )
    speed = chain.increments.encoder_speed[:, 0]
    s4 = sinc(0.25 * turn)
    quarter_dir = unit(theta - 0.25 * turn)
    dz_ds = np.zeros((state.shape[0], 2, N_NAV))
    dz_ds[:, :, VX:] = np.eye(2)
    dz_ds[:, :, THETA] = -perpendicular(half + speed[:, None] * u_mid)
    dz_dturn = (
        -0.125 * sinc_derivative(0.25 * turn)[:, None] * rotated
        + 0.125 * s4[:, None] * perpendicular(rotated)
        + 0.5 * speed[:, None] * perpendicular(u_mid)
    )
    dz_dq = _outer(dz_dturn, chain.turn_wrt_increments[:, 0])
    dz_dq[:, :, Q_SPEED] -= u_mid
    dz_dq[:, :, Q_ACC_X] -= 0.5 * s4[:, None] * quarter_dir
    dz_dq[:, :, Q_ACC_Y] -= 0.5 * s4[:, None] * perpendicular(quarter_dir)
    dz_dp = chain.wrt_parameters(dz_dq[:, None])[:, 0]
    return -np.concatenate([dz_ds, dz_dp], axis=-1)


#: Linearisation points of :func:`angular_rate_difference`'s Jacobian (see there).
RATE_LINEARISATIONS: tuple[str, ...] = VELOCITY_LINEARISATIONS


def predicted_rate_readings(
    block: NavInputs,
    parameters: np.ndarray,
    speed: np.ndarray,
    rate: np.ndarray,
    nominal_track_width_m: float | None = None,
) -> NavInputs:
    """``block`` with its raw wheel speeds and gyro integrals replaced by predictions.

    From a mean speed per step ``speed`` (K, J) [m/s] and a yaw rate ``rate`` (K,) [rad/s] that
    do not come from this block's encoder or gyro readings (the schemes use the INS velocity along
    the heading and the corrected gyro rate of the previous block): r̂_L,R = (v̂ ∓ ω̂ b/2)/(1 + s_L,R)
    and Ĝ = (ω̂ − b_g) Δt/(1 + s_g), so the predicted encoder and gyro rates both equal ω̂.
    Availability masks are kept.
    """
    p = P.check_parameters(parameters, block.runs)
    b_nom = block.nominal_track_width_m if nominal_track_width_m is None else nominal_track_width_m
    track = (1.0 + p[:, P.S_TRACK, None]) * float(b_nom)
    half_difference = 0.5 * np.asarray(rate)[:, None] * track
    left = (speed - half_difference) / (1.0 + p[:, P.S_LEFT, None])
    right = (speed + half_difference) / (1.0 + p[:, P.S_RIGHT, None])
    gyro = (np.asarray(rate)[:, None] - p[:, P.B_GYRO, None]) / (1.0 + p[:, P.S_GYRO, None])
    return block.unchecked_copy(  # the same (K, J) shapes
        encoder_left=np.where(block.encoder_available, left, 0.0),
        encoder_right=np.where(block.encoder_available, right, 0.0),
        gyro_integral=np.where(block.gyro_available, gyro * block.dt[None, :], 0.0),
    )


def angular_rate_difference(
    parameters: np.ndarray,
    block: NavInputs,
    nominal_track_width_m: float | None = None,
    linearisation: str = "prediction",
    at: tuple[np.ndarray, NavInputs] | None = None,
) -> ErrorMeasurement:
    """(ii) z_ω: mean encoder minus gyro yaw rate over the block steps where both exist.

    z always uses the measured readings with ``parameters``. Where H is evaluated
    (``linearisation``):

    * "prediction" (what the schemes use): at ``at`` = (parameters, readings) — the
      linearisation-point parameters and a block of predicted readings
      (:func:`predicted_rate_readings`) that hold none of this block's encoder or gyro noise;
      default: ``parameters`` and the block's readings predicted at zero yaw rate and the measured
      mean speed — only for callers without a prediction (tests).
    * "measurement": at the measured readings, H = −∂z/∂p exactly — the derivation's check. A
      filter must not use it: the encoder columns H_{s_D} = Σ ω_enc Δt/((1 + s_D) ΔT),
      H_{s_L,R} ∝ Σ r_{L,R} Δt then carry the encoder noise that also enters z, and H_{s_g} = ΣG/ΔT
      the gyro noise (E[H z] ≠ 0); at 100 Hz on a straight line (true ω ≈ 0) H_{s_D} is pure tick
      noise correlated with z and the updates bias s_D, s_L, s_R.
    """
    if linearisation not in RATE_LINEARISATIONS:
        raise ValueError(
            f"linearisation must be one of {RATE_LINEARISATIONS}, got {linearisation!r}"
        )
    chain = increment_chain(block, parameters, None, nominal_track_width_m)
    inc = chain.increments
    both = block.encoder_available & block.gyro_available
    weight = np.where(both, block.dt[None, :], 0.0)
    span = np.sum(weight, axis=1)
    valid = span > 0
    safe = np.where(valid, span, 1.0)
    z = np.sum(np.where(both, inc.encoder_rate * block.dt - inc.gyro_increment, 0.0), axis=1) / safe
    if linearisation == "prediction":
        if at is None:
            at = (
                chain.parameters,
                predicted_rate_readings(
                    block,
                    chain.parameters,
                    inc.encoder_speed,
                    np.zeros(block.runs),
                    nominal_track_width_m,
                ),
            )
        chain = increment_chain(at[1], at[0], None, nominal_track_width_m)
    dz_dq = np.zeros((*both.shape, 5))  # per step: ∂(ω_enc Δt − Δθ_g)/∂q on the used steps
    dz_dq[..., Q_RATE] = weight
    dz_dq[..., Q_GYRO] = -both.astype(np.float64)
    dz_dp = np.sum(chain.wrt_parameters(dz_dq), axis=1) / safe[:, None]
    h = np.zeros((block.runs, 1, N_ERROR_STATES))
    h[:, 0, _PARAM] = -dz_dp
    return ErrorMeasurement(
        difference=np.where(valid, z, 0.0)[:, None],
        jacobian=np.where(valid[:, None, None], h, 0.0),
        valid=valid[:, None],
        names=("angular_rate",),
        times=np.array([0.5 * (block.start_time + block.end_time)]),
    )


def predicted_angular_rate_difference(
    parameters: np.ndarray,
    block: NavInputs,
    lin_parameters: np.ndarray,
    speed: np.ndarray,
    rate: np.ndarray,
    nominal_track_width_m: float | None = None,
    raw: np.ndarray | None = None,
) -> ErrorMeasurement:
    """:func:`angular_rate_difference` with linearisation "prediction" at ``lin_parameters`` and
    the readings :func:`predicted_rate_readings` makes of ``speed`` (K, J) [m/s] and ``rate``
    (K,) [rad/s] — what the schemes use — in one compiled call
    (:func:`fusion_arch.nav.compiled.angular_rate_rows`); the numpy route is its reference (equal
    to round-off, ``tests/nav/test_compiled_rows.py``, every sensor dropout). ``raw``: the
    block's :meth:`~fusion_arch.nav.preintegration.NavInputs.raw_integrals` if already formed."""
    from fusion_arch.nav.compiled import angular_rate_rows  # numba: loaded on first use

    b_nom = block.nominal_track_width_m if nominal_track_width_m is None else nominal_track_width_m
    z, h, valid = angular_rate_rows(
        np.ascontiguousarray(P.check_parameters(parameters, block.runs)),
        np.ascontiguousarray(P.check_parameters(lin_parameters, block.runs)),
        block.raw_integrals() if raw is None else raw,
        block.availability(),
        contiguous(block.dt),
        contiguous(speed),
        contiguous(rate),
        float(b_nom),
    )
    return ErrorMeasurement(
        difference=z,
        jacobian=h,
        valid=valid,
        names=("angular_rate",),
        times=np.array([0.5 * (block.start_time + block.end_time)]),
    )


def compass_weights(block: NavInputs) -> np.ndarray:
    """(C, J) weights w: θ(t_c) = θ(t_f) − Σ_l w[c, l] Δθ_l for the block's compass samples."""
    step = block.compass_step
    if np.any(step < 0):
        raise ValueError("compass samples must lie inside the nav block (compass_step >= 0)")
    alpha = (block.compass_time - block.time_start[step]) / block.dt[step]
    index = np.arange(block.steps)[None, :]
    return np.where(
        index > step[:, None], 1.0, np.where(index == step[:, None], 1.0 - alpha[:, None], 0.0)
    )


def compass_difference(
    state: np.ndarray,
    parameters: np.ndarray,
    block: NavInputs,
    nominal_track_width_m: float | None = None,
) -> ErrorMeasurement:
    """(iii) z_c: corrected compass minus nav heading for every compass sample in the block."""
    s = check_state(state, block.runs)
    p = P.check_parameters(parameters, block.runs)
    weights = compass_weights(block)  # (C, J)
    chain = increment_chain(block, p, None, nominal_track_width_m)
    inc = chain.increments
    heading = s[:, THETA, None] - inc.heading_increment @ weights.T  # (K, C)
    valid = block.compass_available
    raw = np.where(valid, block.compass_heading, 0.0)
    z = wrap_angle(raw + p[:, P.B_COMPASS, None] - heading)
    m = weights.shape[0]
    h = np.zeros((block.runs, m, N_ERROR_STATES))
    h[:, :, THETA] = 1.0
    h[:, :, N_NAV + P.B_COMPASS] = -1.0
    h[:, :, _PARAM] -= np.einsum("cj,kjp->kcp", weights, chain.turn_wrt_parameters)
    return ErrorMeasurement(
        difference=np.where(valid, z, 0.0),
        jacobian=np.where(valid[..., None], h, 0.0),
        valid=valid,
        names=tuple("compass" for _ in range(m)),
        times=np.asarray(block.compass_time, dtype=np.float64),
    )


def apply_correction(
    state: np.ndarray, parameters: np.ndarray, error: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(state, parameters) + δ̂: the corrected estimate, true ≈ estimate + δ̂ (heading wrapped)."""
    s = np.asarray(state, dtype=np.float64)
    s = check_state(s, s.shape[0] if s.ndim == 2 else -1)
    e = np.asarray(error, dtype=np.float64)
    if e.shape != (s.shape[0], N_ERROR_STATES):
        raise ValueError(
            f"error state must have shape ({s.shape[0]}, {N_ERROR_STATES}), got {e.shape}"
        )
    p = P.check_parameters(parameters, s.shape[0])
    corrected = s + e[:, :N_NAV]
    corrected[:, THETA] = wrap_angle(corrected[:, THETA])
    return corrected, p + e[:, _PARAM]


def error_between(
    true_state: np.ndarray,
    true_parameters: np.ndarray,
    state: np.ndarray,
    parameters: np.ndarray,
) -> np.ndarray:
    """δ = true − estimate (K, 15), heading wrapped; the inverse of :func:`apply_correction`."""
    t = np.asarray(true_state, dtype=np.float64)
    s = check_state(state, t.shape[0])
    t = check_state(t, s.shape[0])
    delta = np.concatenate(
        [t - s, np.asarray(true_parameters, dtype=np.float64) - np.asarray(parameters)], axis=1
    )
    delta[:, THETA] = wrap_angle(delta[:, THETA])
    return delta
