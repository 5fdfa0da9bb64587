r"""Error-state models of the indirect schemes: the block transition and the sensor differences.

The maths — the 15-state error δ = true − navigation, its block transition Φ, Q_d, and the
measured differences z = H δ + v — is derived in :mod:`fusion_arch.nav.error_model` (Nasir &
Roth 2012 §2; Maybeck 1979 ch. 6); this module wraps it as models that own their noise:

* :class:`ErrorStateTransition`: δ(t_f) = Φ δ(t_s) + w over a block of navigation steps;
* :class:`VelocityDifference`: INS minus encoder world velocity, as along/across-heading rows;
* :class:`YawRateDifference`: encoder minus gyro yaw rate over the block;
* the compass rows are :class:`fusion_arch.models.compass.CompassHeading`, written against the
  :class:`ErrorStateContext` pose query (the reference of the context's one-call
  ``compass_rows``).

In the filter the innovation of a row is z − H δ̂⁻ (δ̂⁻ the predicted error: zero after a
feedback reset).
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
    wheels_still,
    white_speed_variance,
)
from fusion_arch.models.count_phase import (
    END,
    N_PHASES,
    PHASE_NAMES,
    encoder_rate_columns,
    phase_transition,
    phase_variance,
)
from fusion_arch.nav import parameters as P
from fusion_arch.nav.arc import arc_displacement, unit
from fusion_arch.nav.error_model import (
    ERROR_STATE_NAMES,
    N_NAV,
    ErrorMeasurement,
    ErrorStateNoise,
    block_error_model,
    increment_chain,
    predicted_angular_rate_difference,
    predicted_velocity_difference,
    step_jacobians,
    transition_arguments,
)
from fusion_arch.nav.navigation import INS_ACCELEROMETER, THETA, VX, NavTrajectory
from fusion_arch.nav.preintegration import NavInputs

#: The error layout: pose, INS velocity, the ten parameter errors (the 15 states of
#: ``nav.error_model``) and the four encoder count phases (:mod:`.count_phase`).
ERROR_STATE = StateLayout(
    names=(*ERROR_STATE_NAMES, *PHASE_NAMES),
    groups={
        "pose": ERROR_STATE_NAMES[:3],
        "navigation": ERROR_STATE_NAMES[:N_NAV],
        "parameters": ERROR_STATE_NAMES[N_NAV:],
        "count_phases": PHASE_NAMES,
    },
)
_N15 = len(ERROR_STATE_NAMES)
_PHASES = slice(_N15, _N15 + N_PHASES)


@dataclass(frozen=True)
class ErrorStateContext:
    """The indirect schemes' view of one filter interval (a :class:`~fusion_arch.models.base.
    BlockContext`): the navigation over the block, the parameters it ran with, and the prior
    error mean and covariance at the block end t_f."""

    block: NavInputs
    trajectory: NavTrajectory
    parameters: np.ndarray
    error: np.ndarray
    covariance: np.ndarray
    nominal_track_width_m: float
    #: (K,) [rad/s] corrected gyro rate of the previous block (0 before the first)
    previous_rate: np.ndarray | None = None

    @property
    def final_state(self) -> np.ndarray:
        """(K, 5) navigation state at t_f."""
        return self.trajectory.final_state

    def linearisation_point(self) -> tuple[np.ndarray, np.ndarray]:
        """(state (K, 5), parameters (K, 10)) where Jacobians are evaluated: the navigation
        solution itself, the point z is computed at, so z ≈ H δ to first order (the EKF's
        expansion point; Maybeck 1979 §6.3). For a feed-forward filter this is the drifting
        navigation, not navigation + δ̂: measured on paper_corridor (20 runs), H at nav + δ̂ made
        the feed-forward filter 1.3–1.7× worse at 10–100 Hz (first-order inconsistent with z)."""
        return self.final_state, self.parameters

    def predicted_speed_and_rate(self) -> tuple[np.ndarray, np.ndarray]:
        """((K, J) [m/s], (K,) [rad/s]) the mean speed per step and the yaw rate from which the
        block's wheel speeds and gyro integrals are predicted without its own encoder or gyro
        readings (``nav.error_model.predicted_rate_readings``): the speed from the INS velocity
        corrected by the prior error mean (v_ins + δ̂_v⁻) along the mid-step heading — the
        block-start INS speed on steps where the INS is slaved to the encoders — and the yaw rate
        of the previous block. z_ω does not depend on the INS, so the speed is not part of z's
        expansion point; it only scales the wheel-scale columns and is best the estimate of the
        true speed (for a feed-forward filter, whose INS drifts uncorrected, taking v_ins alone
        made it 1.3× worse at 1–10 Hz on paper_corridor)."""
        trajectory = self.trajectory
        correction = self.error[:, None, VX:N_NAV]
        velocity = 0.5 * (trajectory.previous_states + trajectory.states)[..., VX:] + correction
        turn = trajectory.increments.heading_increment
        mid = trajectory.previous_states[..., THETA] + 0.5 * turn
        speed = np.sum(velocity * unit(mid), axis=-1)
        start = trajectory.initial_state
        start_velocity = start[:, VX:] + self.error[:, VX:N_NAV]
        start_speed = np.sum(start_velocity * unit(start[:, THETA]), axis=-1)
        integrated = trajectory.increments.ins_source == INS_ACCELEROMETER
        speed = np.where(integrated, speed, start_speed[:, None])
        rate = np.zeros(self.block.runs) if self.previous_rate is None else self.previous_rate
        return speed, rate

    def linear_prediction(self, jacobian: np.ndarray) -> np.ndarray:
        """(K, m) H δ̂⁻: the part of h the prior error mean predicts."""
        return np.einsum("kmn,kn->km", jacobian, self.error)

    def heading_at(self, times: np.ndarray, compiled: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Navigation heading at instants of the block and ∂δθ(t)/∂δ(t_f).

        The nav heading at t in step i, α = (t − τ_{i−1})/Δt_i, written relative to t_f:
        θ(t) = θ_J − Σ_l w_l Δθ_l with w_l = 1 (l > i), 1 − α (l = i), 0 (l < i); heading
        increments do not depend on the nav state, so ∂δθ(t)/∂δ = e_θ − Σ_l w_l ∂Δθ_l/∂p (the
        process noise between t and t_f is neglected). See ``nav.error_model`` (iii).

        ``compiled``: one numba call (:func:`fusion_arch.nav.compiled.heading_query`: the step
        weights, :func:`~fusion_arch.nav.compiled.heading_rows` and the Jacobian); else the
        numpy route through the increment chain, its reference (equal to round-off,
        ``tests/nav/test_compiled_context_rows.py``).
        """
        if compiled:
            from fusion_arch.nav.compiled import heading_query  # numba: loaded on first use

            heading, jacobian, inside = heading_query(
                *self._heading_arguments(), contiguous(times), ERROR_STATE.size
            )
            if not inside:
                raise ValueError("pose queries must lie inside the nav block")
            return heading, jacobian
        weights = _step_weights(self.block, times)  # (C, J)
        jacobian = np.zeros((self.block.runs, weights.shape[0], ERROR_STATE.size))
        jacobian[:, :, THETA] = 1.0
        chain = increment_chain(
            self.block, self.parameters, self.trajectory.increments, self.nominal_track_width_m
        )
        heading = self.final_state[:, THETA, None] - chain.increments.heading_increment @ weights.T
        jacobian[:, :, N_NAV:_N15] -= np.einsum("cj,kjp->kcp", weights, chain.turn_wrt_parameters)
        return heading, jacobian

    def _heading_arguments(self) -> tuple[np.ndarray, ...]:
        """The block's arguments of :func:`fusion_arch.nav.compiled.heading_query` (and of
        ``compass_model_rows``, which calls it), before the query instants."""
        block, inc = self.block, self.trajectory.increments
        return (
            contiguous(self.final_state[:, THETA]),
            contiguous(inc.heading_increment),
            contiguous(inc.heading_source, np.int8),
            contiguous(inc.encoder_rate),
            self.trajectory.raw,
            contiguous(block.dt),
            contiguous(block.time),
            contiguous(self.parameters),
            contiguous(inc.track_width),
        )

    def compass_rows(
        self, variance: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(innovation, H, variance, valid) (K, C) of ``models.compass.CompassHeading`` for the
        block's compass samples in one numba call
        (:func:`fusion_arch.nav.compiled.compass_model_rows`: :meth:`heading_at`'s query, the
        b_c column, the wrapped residual and H δ̂⁻); the model's generic route through
        :meth:`heading_at` and :meth:`parameter` is its reference (equal to round-off,
        ``tests/nav/test_compiled_context_rows.py``)."""
        from fusion_arch.nav.compiled import compass_model_rows  # numba: loaded on first use

        block = self.block
        innovation, jacobian, variances, valid, inside = compass_model_rows(
            *self._heading_arguments(),
            contiguous(block.compass_time),
            contiguous(self.error),
            contiguous(block.compass_heading),
            contiguous(block.compass_available, np.bool_),
            P.PARAMETER_INDEX["b_compass"],
            ERROR_STATE.index("db_compass"),
            float(variance),
        )
        if not inside:
            raise ValueError("pose queries must lie inside the nav block")
        return innovation, jacobian, variances, valid

    def position_at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Navigation position at instants of the block and ∂δp(t)/∂δ(t_f).

        The position at t in step i follows the step's arc for the fraction α of it; its error
        is taken as that at the end τ_i of step i (the arc inside one navigation step is
        neglected). Writing the later position increments backwards from t_f,

            δp(τ_i) = δp_f − Σ_{l>i} (A_l^{pθ} δθ_{l−1} + A_l^{pv} δv_{l−1} + B_l^{p} δp),
            δθ_{l−1} = δθ_f − Σ_{m≥l} B_m^{θ} δp   (heading increments depend on p only),

        with A_l, B_l the step transitions of ``nav.error_model``, gives H exactly in the
        normal mode. Where a step's distance comes from the INS velocity (encoders missing),
        δv_{l−1} is taken as δv_f. The process noise between τ_i and t_f is neglected, as for the
        compass.
        """
        block, trajectory = self.block, self.trajectory
        times = np.asarray(times, dtype=np.float64)
        step = _steps_of(block, times)
        alpha = (times - block.time_start[step]) / block.dt[step]
        before = trajectory.previous_states[:, step]  # (K, C, 5)
        turn = trajectory.increments.heading_increment[:, step]
        distance = trajectory.speed[:, step] * block.dt[step]
        position = before[..., :2] + arc_displacement(
            alpha * distance, before[..., THETA], alpha * turn
        )
        jacobians = step_jacobians(trajectory, self.nominal_track_width_m)
        a, b = jacobians.nav_transition, jacobians.parameter_coupling  # (K, J, 5, 5|10)
        heading_rows = _suffix_sum(b[:, :, THETA, :], inclusive=True)  # Σ_{m≥l} B_m^θ
        terms_p = b[:, :, :2, :] - a[:, :, :2, THETA, None] * heading_rows[:, :, None, :]
        later_p = _suffix_sum(terms_p, inclusive=False)[:, step]  # Σ_{l>i}
        later_theta = _suffix_sum(a[:, :, :2, THETA], inclusive=False)[:, step]
        later_v = _suffix_sum(a[:, :, :2, VX:], inclusive=False)[:, step]
        jacobian = np.zeros((block.runs, times.size, 2, ERROR_STATE.size))
        jacobian[..., 0, 0] = jacobian[..., 1, 1] = 1.0
        jacobian[..., THETA] = -later_theta
        jacobian[..., VX:N_NAV] = -later_v
        jacobian[..., N_NAV:_N15] = -later_p
        return position, jacobian

    def parameter(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Parameter value p̂ (K,) and ∂(p̂ + δp)/∂δ = e_{δp}."""
        index = P.PARAMETER_INDEX[name]
        jacobian = np.zeros((self.block.runs, ERROR_STATE.size))
        jacobian[:, N_NAV + index] = 1.0
        return self.parameters[:, index], jacobian


def _steps_of(block: NavInputs, times: np.ndarray) -> np.ndarray:
    """(C,) the nav step (τ_{j−1}, τ_j] of the block holding each instant."""
    step = np.searchsorted(block.time, times, side="left")
    if np.any(step >= block.steps) or np.any(times <= block.start_time):
        raise ValueError("pose queries must lie inside the nav block")
    return step


def _suffix_sum(values: np.ndarray, inclusive: bool) -> np.ndarray:
    """Σ over steps m ≥ l (inclusive) or m > l of values (K, J, ...), for every l (axis 1)."""
    total = np.flip(np.cumsum(np.flip(values, axis=1), axis=1), axis=1)
    return total if inclusive else total - values


def _step_weights(block: NavInputs, times: np.ndarray) -> np.ndarray:
    """(C, J) weights w: θ(t_c) = θ(t_f) − Σ_l w[c, l] Δθ_l for instants inside the block."""
    step = _steps_of(block, times)
    alpha = (times - block.time_start[step]) / block.dt[step]
    index = np.arange(block.steps)[None, :]
    return np.where(
        index > step[:, None], 1.0, np.where(index == step[:, None], 1.0 - alpha[:, None], 0.0)
    )


class ErrorStateTransition:
    """Φ and Q_d of a navigation block: the 15 navigation and parameter errors by
    ``nav.error_model`` (suffix products of the per-step error transitions, exact product over
    the block; white sensor noise and parameter random walks of ``noise``), augmented with the
    count phases (:mod:`.count_phase`): ε_s ← ε_e, a fresh ε_e for a wheel that counted, and the
    block's distance error ½ Σ_w (1 + s_w)(ε_e,w − ε_s,w) along the final heading in the
    position rows."""

    def __init__(self, noise: ErrorStateNoise, tick_length_m: float = 0.0) -> None:
        self.noise = noise
        self.tick_length_m = float(tick_length_m)

    def block(
        self, trajectory: NavTrajectory, compiled: bool = True
    ) -> tuple[np.ndarray, np.ndarray]:
        """(Φ, Q_d) (K, 19, 19) of the block. ``compiled``: the step noise, the 15-state
        transition and the count phases in one numba call
        (:func:`fusion_arch.nav.compiled.error_state_transition`); else ``block_error_model``
        and the count phases appended by the numpy route below, its reference (equal to
        round-off, ``tests/nav/test_compiled_context_rows.py``)."""
        if compiled:
            return self._compiled_block(trajectory)
        model = block_error_model(trajectory, self.noise)
        k = model.transition.shape[0]
        f_phase, g_phase = phase_transition(trajectory.inputs, self.tick_length_m)
        counting = g_phase[:, END, :].diagonal(axis1=1, axis2=2)  # (K, 2)
        scales = 1.0 + trajectory.parameters[:, [P.S_LEFT, P.S_RIGHT]]  # (K, 2)
        direction = unit(trajectory.final_state[:, THETA])  # (K, 2)
        c_end = 0.5 * direction[:, :, None] * scales[:, None, :]  # ∂δp/∂ε_e (K, 2, 2)
        phi = np.zeros((k, ERROR_STATE.size, ERROR_STATE.size))
        phi[:, :_N15, :_N15] = model.transition
        # δp += C_e ε_e,new − C_e ε_s,new with ε_s,new = ε_e,old and ε_e,new = ε_e,old if standing
        phi[:, :2, _N15 + END.start : _N15 + END.stop] = -c_end * counting[:, None, :]
        phi[:, _PHASES, _PHASES] = f_phase
        g = np.zeros((k, ERROR_STATE.size, 2))
        g[:, :2, :] = c_end * counting[:, None, :]
        g[:, _PHASES, :] = g_phase
        q = np.zeros_like(phi)
        q[:, :_N15, :_N15] = model.process_noise
        q += phase_variance(self.tick_length_m) * g @ np.swapaxes(g, 1, 2)
        return phi, q

    def _compiled_block(self, trajectory: NavTrajectory) -> tuple[np.ndarray, np.ndarray]:
        from fusion_arch.nav.compiled import error_state_transition  # numba: loaded on use

        inputs, noise = trajectory.inputs, self.noise
        return error_state_transition(
            *transition_arguments(trajectory),
            float(noise.encoder_speed_std),
            float(noise.gyro_noise_density),
            float(noise.accel_noise_density),
            contiguous(noise.parameter_random_walk),
            contiguous(inputs.encoder_left),
            contiguous(inputs.encoder_right),
            contiguous(inputs.encoder_available, np.bool_),
            np.ascontiguousarray(trajectory.final_state[:, THETA]),
            phase_variance(self.tick_length_m),
        )


def _rows(
    rows: ErrorMeasurement,
    variance: np.ndarray,
    context: ErrorStateContext,
    phase_columns: np.ndarray | None = None,
) -> MeasurementRows:
    """The 15-column rows of ``nav.error_model`` in the full layout, with their count-phase
    columns (K, m, 4) if any."""
    k, m = rows.valid.shape
    jacobian = np.zeros((k, m, ERROR_STATE.size))
    jacobian[..., :_N15] = rows.jacobian
    if phase_columns is not None:
        jacobian[..., _PHASES] = np.where(rows.valid[..., None], phase_columns, 0.0)
    return MeasurementRows.build(
        rows.difference - context.linear_prediction(jacobian),
        jacobian,
        variance,
        rows.valid,
        rows.names,
    )


class VelocityDifference(MeasurementModel):
    """INS minus encoder world velocity at the midpoint of the block's last step (2 rows).

    z_v and H as derived in ``nav.error_model`` (i), rotated into along/across-heading rows (same
    information; their noise covariance is diagonal there): R = diag(σ²/2, ρ·σ²/2) with σ the
    per-sample wheel-speed noise, ticks included (mean of two wheels) and ρ =
    ``across_variance_ratio``. The encoders measure no lateral velocity, so the across row is in
    principle sharper; with a near-zero across variance, unmodelled lateral effects drove s_acc_y
    away from the truth (×8 on the UMBmark squares), so the default stays isotropic (1.0). H is
    evaluated at the context's linearisation point with the wheel speeds the INS predicts there,
    never at the measured ones (``velocity_difference``, "prediction": E[H v] = 0).

    The tick error of the last step is treated as white here, not through the count phases
    (:mod:`.count_phase`): it is the wheels' *sum*, uncorrelated with the yaw-rate row's
    *difference*, and with the phase columns (R left with the white speed noise alone) the
    fresh-phase model's error — at constant speed consecutive phases advance almost
    deterministically — biased the wheel scales (+0.035 on paper_corridor at 100 Hz).
    """

    stream = "accelerometer"
    row_names = ("velocity_along", "velocity_across")

    def __init__(
        self,
        encoder_speed_std: float,
        across_variance_ratio: float,
        encoder_white_std: float = 0.0,
    ) -> None:
        if not across_variance_ratio > 0:
            raise ValueError("across_velocity_variance_ratio must be positive")
        self.encoder_speed_std = float(encoder_speed_std)
        self.encoder_white_std = min(float(encoder_white_std), self.encoder_speed_std)
        self.across_variance_ratio = float(across_variance_ratio)

    def variance(self, block: NavInputs) -> np.ndarray:
        """(K, 2) [m²/s²] along and across noise variances; a block standing still keeps the
        tick part and the standstill figure of the white part (``models.base.wheels_still``)."""
        per_sample = speed_sample_variance(self.encoder_speed_std, self.encoder_white_std, block)
        along = 0.5 * per_sample
        return np.stack([along, along * self.across_variance_ratio], axis=1)

    def measure(self, context: ErrorStateContext, compiled: bool = True) -> MeasurementRows:
        """The two rows of the block. ``compiled``: in one numba call
        (:func:`fusion_arch.nav.compiled.velocity_model_rows`); else by the numpy route below,
        its reference (equal to round-off, ``tests/nav/test_compiled_context_rows.py``)."""
        if compiled:
            return self._compiled_rows(context)
        rows = predicted_velocity_difference(
            context.final_state,
            context.parameters,
            context.block,
            context.nominal_track_width_m,
            at=context.linearisation_point(),
            raw=context.trajectory.raw,
        )
        rows = _along_across(rows, context.final_state[:, THETA])
        return _rows(rows, self.variance(context.block), context)

    def _compiled_rows(self, context: ErrorStateContext) -> MeasurementRows:
        from fusion_arch.nav.compiled import velocity_model_rows  # numba: loaded on first use

        block = context.block
        lin_state, lin_parameters = context.linearisation_point()
        white = self.encoder_white_std
        rows = velocity_model_rows(
            contiguous(context.final_state),
            contiguous(context.parameters),
            contiguous(lin_state),
            contiguous(lin_parameters),
            context.trajectory.raw,
            block.availability(),
            contiguous(block.dt),
            float(context.nominal_track_width_m),
            contiguous(context.error),
            self.encoder_speed_std**2 - white**2,
            white**2,
            standstill_white_variance(white),
            self.across_variance_ratio,
        )
        return MeasurementRows.from_kernel(rows, self.row_names)


class YawRateDifference(MeasurementModel):
    """Encoder minus gyro yaw rate over the block steps where both exist (1 row).

    z_ω and H as derived in ``nav.error_model`` (ii). Noise over ΔT = Σ Δt of the used steps:
    the gyro's N_g²/ΔT and 2σ_w²Δt/(b²ΔT) for white speed noise; the tick errors telescope to
    the block's count phases (:mod:`.count_phase`); a block standing still (every wheel reading
    exactly 0, ``models.base.wheels_still``) has the standstill figure in place of the white
    speed noise — the zero-rate update that pins the gyro bias at rest; columns
    ∂z/∂(ε_s,L, ε_s,R, ε_e,L, ε_e,R) = (−(1+s_L), (1+s_R), (1+s_L), −(1+s_R))/(b ΔT) when the row
    spans the whole block; otherwise (a sensor missing on some step) they are treated as white,
    2·(ℓ²/6)/(b²ΔT²). The white gyro noise
    also drives δθ; this correlation with the process noise is neglected, as usual. H is
    evaluated at the linearisation-point parameters on the readings the context predicts without
    this block's encoders or gyro (``nav.error_model.predicted_rate_readings`` of
    :meth:`ErrorStateContext.predicted_speed_and_rate`), so it holds none of the measurement noise
    of z (E[H v] = 0).
    """

    stream = "gyro"
    row_names = ("angular_rate",)

    def __init__(
        self,
        gyro_noise_density: float,
        encoder_tick_m: float,
        encoder_white_std: float,
    ) -> None:
        self.gyro_noise_density = float(gyro_noise_density)
        self.encoder_tick_m = float(encoder_tick_m)
        self.encoder_white_std = float(encoder_white_std)

    def variance(
        self,
        block: NavInputs,
        nominal_track_width_m: float,
        parameters: np.ndarray,
        phases_modelled: np.ndarray,
    ):
        """(K, 1) [rad²/s²] noise variance of the block's rate difference."""
        span = float(np.sum(block.dt))
        track = (1.0 + parameters[:, P.S_TRACK]) * nominal_track_width_m
        ticks = 2.0 * self.encoder_tick_m**2 / 6.0 / (track * span) ** 2
        ticks = np.where(phases_modelled, 0.0, ticks)
        white_variance = white_speed_variance(self.encoder_white_std, wheels_still(block))
        white = 2.0 * white_variance * float(np.mean(block.dt)) / (track**2 * span)
        return (self.gyro_noise_density**2 / span + ticks + white)[:, None]

    def measure(self, context: ErrorStateContext, compiled: bool = True) -> MeasurementRows:
        """The row of the block. ``compiled``: in one numba call
        (:func:`fusion_arch.nav.compiled.rate_model_rows`); else by the numpy route below, its
        reference (equal to round-off, ``tests/nav/test_compiled_context_rows.py``)."""
        if compiled:
            return self._compiled_rows(context)
        block = context.block
        _, parameters = context.linearisation_point()
        rows = predicted_angular_rate_difference(
            context.parameters,
            block,
            parameters,
            *context.predicted_speed_and_rate(),
            context.nominal_track_width_m,
            raw=context.trajectory.raw,
        )
        whole = np.all(block.encoder_available & block.gyro_available, axis=1)  # (K,)
        span = float(np.sum(block.dt))
        track = (1.0 + parameters[:, P.S_TRACK]) * context.nominal_track_width_m
        columns = encoder_rate_columns(
            parameters[:, P.S_LEFT], parameters[:, P.S_RIGHT], track, span
        )
        phases = np.where(whole[:, None], columns, 0.0)[:, None, :]
        variance = self.variance(block, context.nominal_track_width_m, parameters, whole)
        return _rows(rows, variance, context, phases)

    def _compiled_rows(self, context: ErrorStateContext) -> MeasurementRows:
        from fusion_arch.nav.compiled import rate_model_rows  # numba: loaded on first use

        block, trajectory = context.block, context.trajectory
        _, lin_parameters = context.linearisation_point()
        previous_rate = context.previous_rate
        if previous_rate is None:
            previous_rate = np.zeros(block.runs)
        rows = rate_model_rows(
            contiguous(context.parameters),
            contiguous(lin_parameters),
            trajectory.raw,
            block.availability(),
            contiguous(block.dt),
            contiguous(trajectory.previous_states),
            contiguous(trajectory.states),
            contiguous(trajectory.increments.heading_increment),
            contiguous(trajectory.increments.ins_source, np.int8),
            contiguous(trajectory.initial_state),
            contiguous(context.error),
            contiguous(previous_rate),
            float(context.nominal_track_width_m),
            self.gyro_noise_density,
            self.encoder_tick_m,
            self.encoder_white_std**2,
            standstill_white_variance(self.encoder_white_std),
        )
        return MeasurementRows.from_kernel(rows, self.row_names)


def _along_across(rows: ErrorMeasurement, heading: np.ndarray) -> ErrorMeasurement:
    """World-frame velocity-difference rows turned into along/across-heading rows."""
    c, s = np.cos(heading), np.sin(heading)
    rot = np.stack([np.stack([c, s], axis=1), np.stack([-s, c], axis=1)], axis=1)  # (K, 2, 2) = Rᵀ
    return ErrorMeasurement(
        difference=np.einsum("kij,kj->ki", rot, rows.difference),
        jacobian=np.einsum("kij,kjn->kin", rot, rows.jacobian),
        valid=rows.valid,
        names=("velocity_along", "velocity_across"),
        times=rows.times,
    )
