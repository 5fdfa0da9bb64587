"""Direct pre-filter (Sasiadek & Hartana 2000; Nasir & Roth 2012, Fig. 4).

"Dead reckoning measurements and inertial navigation system measurements are filtered
separately and the errors between these filtered measurements are used to correct measurement
from any one method" (Nasir & Roth 2012 §4). Two pre-filters on total quantities, each with only
its own sensor model, iterate at ``filter.rate_hz`` on interval-aggregated readings; a fusion
step combines their outputs by their covariances; no measurement couples the two filters, so
neither estimates the other's sensor errors (no mutual estimation — the defining weakness of
this architecture).

* **Dead-reckoning filter** — state (v, ω) [interval means], random walks driven by white
  acceleration and angular acceleration (Q_vv = q_a² ΔT, Q_ωω = q_α² ΔT: the same motion model
  at every filter rate), and its heading θ_D (θ_D,s at the interval start,
  θ_D ← θ_D,s + ω ΔT). Measurements: the interval-mean raw wheel speeds
  r_L,R = (v ∓ ω b/2)/(1 + s_L,R), b = (1 + s_D) b_nom. The wheel calibration s_L, s_R, s_D is
  not estimated (no other sensor sees it in this architecture): it enters as Schmidt *consider*
  parameters (Schmidt 1966; Simon 2006 §7.5) at its prior mean, so its uncertainty and its
  correlation with v, ω and the position are carried and the covariance stays honest about it.
* **Inertial filter** — heading θ_I (θ_I,s at the interval start) propagated by the corrected
  gyro integral, θ_I ← θ_I + (1 + s_g)∫Ω + b_g ΔT (prior-mean s_g), the gyro bias b_g (random
  walk) and the compass bias b_c; each accepted compass reading measures θ_I(t_c) − b_c, θ_I
  interpolated linearly over the interval. Its velocity channel v_I integrates the corrected
  along-track accelerometer, v_I ← v_I + (1 + s_ax)∫a_x + b_ax ΔT, with b_ax (random walk); with
  no velocity reference of its own it only drifts, and the fusion weights it accordingly. Without
  gyro (accelerometer) data for an interval, θ_I (v_I) is held and its variance grows by
  (``gyro_outage_rate_std_rad_per_s``·ΔT)² ((``accelerometer_outage_std_m_per_s2``·ΔT)²).
* **Fusion** — the two filters' errors are independent (disjoint sensors, independent priors
  but for the shared start pose, known to a micrometre), so their heading and speed estimates are
  fused by covariance weighting, the track-to-track fusion of independent estimates
  (Bar-Shalom & Campo 1986 with zero cross-covariance): θ_F = w θ_D + (1 − w) θ_I,
  w = P_II/(P_DD + P_II), and v_F likewise. The position follows the fused outputs along the arc
  p ← p + arc(v_F ΔT, θ_F,s, θ_F − θ_F,s), its covariance propagated through this step's
  Jacobian (weights held). The position is no measurement's state, but it is correlated with
  both filters' headings and speeds, so a later update of either (an accepted compass reading
  after a disturbed stretch) corrects the position it misled — the fusion step's "errors between
  the filtered measurements correct one method". The two filters stay uncorrelated with each
  other (no row has columns of both), so neither corrects the other's states. Position fixes are
  not fused: neither pre-filter owns them.

The output pose is (p, θ_F) with its covariance. Every update is joint: a Schmidt update of
one component at a time is not the joint one.

The loop runs as one compiled call (:func:`fusion_arch.schemes.compiled.direct_prefilter_loop`,
``filter.compiled_loop=true``); the hooks below are its reference, held to it to 1e-9 by
``tests/schemes/test_compiled_loop.py``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.filters.base import UpdateResult
from fusion_arch.gating import CompassGate
from fusion_arch.jit import contiguous
from fusion_arch.log import SensorLog
from fusion_arch.models.base import MeasurementModel, MeasurementRows, StateLayout
from fusion_arch.models.compass import CompassHeading
from fusion_arch.models.count_phase import (
    END,
    PHASE_NAMES,
    START,
    initial_covariance,
    phase_variance,
    with_count_phases,
)
from fusion_arch.nav.arc import arc_displacement, arc_displacement_jacobian
from fusion_arch.nav.direct_model import AggregatedReadings
from fusion_arch.nav.parameters import PARAMETER_INDEX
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

#: One state vector holding the fused position, the dead-reckoning filter (with its consider
#: wheel calibration) and the inertial filter; no model couples the two filters.
PREFILTER_STATE = StateLayout(
    names=(
        "x",
        "y",
        "v",
        "omega",
        "theta_dr",
        "theta_dr_start",
        "s_left",
        "s_right",
        "s_track",
        "theta_inertial",
        "theta_inertial_start",
        "b_gyro",
        "b_compass",
        "v_inertial",
        "b_acc_x",
        *PHASE_NAMES,
    ),
    groups={
        "position": ("x", "y"),
        "dead_reckoning": ("v", "omega", "theta_dr", "theta_dr_start"),
        "inertial": (
            "theta_inertial",
            "theta_inertial_start",
            "b_gyro",
            "b_compass",
            "v_inertial",
            "b_acc_x",
        ),
        "count_phases": PHASE_NAMES,
        "consider": ("s_left", "s_right", "s_track"),
        "parameters": ("s_left", "s_right", "s_track", "b_gyro", "b_compass", "b_acc_x"),
    },
)

_I = {name: i for i, name in enumerate(PREFILTER_STATE.names)}
X, Y, V, W, TD, TDS, SL, SR, SD, TI, TIS, BG, BC, VI, BA = range(15)
N = PREFILTER_STATE.size
_PHASES = PREFILTER_STATE.group("count_phases")
_CONSIDER = tuple(int(i) for i in PREFILTER_STATE.group("consider"))
#: the sensor parameters the state holds (estimated, or carried as consider states)
_ESTIMATED = PREFILTER_STATE.groups["parameters"]


@dataclass(frozen=True)
class PrefilterContext:
    """The pre-filters' view of one interval: predicted state (K, 15), covariance, readings and
    the nominal track width."""

    block: NavInputs
    readings: AggregatedReadings
    state: np.ndarray
    covariance: np.ndarray
    nominal_track_width_m: float

    def linear_prediction(self, jacobian: np.ndarray) -> np.ndarray:
        return np.zeros(jacobian.shape[:2])

    def heading_at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The inertial filter's heading, linearly interpolated: θ_I,s + f·(θ_I − θ_I,s)."""
        frac = (np.asarray(times, dtype=np.float64) - self.readings.start_time) / (
            self.readings.duration
        )
        x = self.state
        heading = x[:, TIS, None] + frac[None, :] * (x[:, TI] - x[:, TIS])[:, None]
        jacobian = np.zeros((x.shape[0], frac.size, PREFILTER_STATE.size))
        jacobian[:, :, TIS], jacobian[:, :, TI] = 1.0 - frac[None, :], frac[None, :]
        return heading, jacobian

    def position_at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError("the pre-filter architecture fuses no position fixes")

    def parameter(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        column = _I[name]
        jacobian = np.zeros((self.state.shape[0], PREFILTER_STATE.size))
        jacobian[:, column] = 1.0
        return self.state[:, column], jacobian


class DeadReckoningWheelSpeeds(MeasurementModel):
    """The dead-reckoning filter's rows: raw interval-mean wheel speeds
    r_L,R = (v ∓ ω b/2)/(1 + s_L,R) − (ε_e − ε_s)/ΔT, b = (1 + s_D) b_nom, with H for v, ω, the
    consider calibration (``nav.direct_model.encoder_measurement``'s partials) and, when the
    encoder covers the interval, the wheel's count phases (:mod:`fusion_arch.models.count_phase`;
    treated as white, the tick errors biased the speed at 100 Hz: −0.67 m along-track on
    paper_corridor); R = σ²·Σ Δt_j²/(Σ Δt_j)², as for the direct filter's wheel rows."""

    stream = "encoders"
    row_names = ("encoder_left", "encoder_right")

    def __init__(self, encoder_speed_std: float) -> None:
        self.encoder_speed_std = float(encoder_speed_std)

    def measure(self, context: PrefilterContext) -> MeasurementRows:
        x, r = context.state, context.readings
        k = x.shape[0]
        half_nominal = 0.5 * context.nominal_track_width_m
        half = (1.0 + x[:, SD]) * half_nominal
        h = np.zeros((k, 2, PREFILTER_STATE.size))
        predicted = np.zeros((k, 2))
        for row, (sign, scale) in enumerate(((-1.0, SL), (1.0, SR))):
            one = 1.0 + x[:, scale]
            predicted[:, row] = (x[:, V] + sign * x[:, W] * half) / one
            h[:, row, V] = 1.0 / one
            h[:, row, W] = sign * half / one
            h[:, row, SD] = sign * x[:, W] * half_nominal / one
            h[:, row, scale] = -predicted[:, row] / one
        whole = r.encoder_coverage >= 1.0 - 1e-9
        per_second = np.where(whole, 1.0 / r.duration, 0.0)
        for w in range(2):
            start, end = _PHASES[START.start + w], _PHASES[END.start + w]
            h[:, w, start], h[:, w, end] = per_second, -per_second
            predicted[:, w] -= per_second * (x[:, end] - x[:, start])
        observed = np.stack([r.encoder_left, r.encoder_right], axis=1)
        variance = self.encoder_speed_std**2 * r.encoder_sample_factor
        valid = np.repeat(r.encoder_available[:, None], 2, axis=1)
        return MeasurementRows.build(
            observed - predicted, h, np.stack([variance, variance], axis=1), valid, self.row_names
        )


class DirectPrefilter(IntervalMeansPlan, FilteringScheme):
    """Separate dead-reckoning and inertial filters, fused by their covariances."""

    compiled_loop_kind = "prefilter"
    compiled_loop_models = (DeadReckoningWheelSpeeds, CompassHeading)

    kind: ClassVar[str] = "direct"
    layout = PREFILTER_STATE
    required_streams: ClassVar[tuple[str, ...]] = ("encoders",)
    optional_streams: ClassVar[tuple[str, ...]] = (
        "gyro",
        "accelerometer",
        "compass",
        "magnetometer",
    )
    #: neither pre-filter owns an absolute position sensor
    pose_measurement_streams: ClassVar[tuple[str, ...]] = ()

    def __init__(
        self,
        name: str,
        filter_settings: FilterSettings,
        gating: CompassGate,
        tuning: Tuning,
        acceleration_density_m_per_s2: float = 0.6,
        angular_acceleration_density_rad_per_s2: float = 1.0,
        initial_position_std_m: float = 1e-6,
        initial_heading_std_rad: float = 1e-6,
        initial_speed_std_m_per_s: float = 1e-3,
        initial_yaw_rate_std_rad_per_s: float = 1e-3,
        gyro_outage_rate_std_rad_per_s: float = 1.0,
        accelerometer_outage_std_m_per_s2: float = 1.0,
    ) -> None:
        super().__init__(name, filter_settings, gating, tuning)
        self.acceleration = float(acceleration_density_m_per_s2)
        self.angular_acceleration = float(angular_acceleration_density_rad_per_s2)
        self.gyro_outage_rate = float(gyro_outage_rate_std_rad_per_s)
        self.accelerometer_outage = float(accelerometer_outage_std_m_per_s2)
        self.initial_std = (
            initial_position_std_m,
            initial_heading_std_rad,
            initial_speed_std_m_per_s,
            initial_yaw_rate_std_rad_per_s,
        )
        self.core_models = (
            DeadReckoningWheelSpeeds(tuning.encoder_speed_std),
            CompassHeading(tuning.compass_std**2 + gating.residual_heading_variance),
        )

    # ------------------------------------------------------------------ the loop's hooks
    def start(self, log: SensorLog, inputs: NavInputs) -> Belief:
        k = inputs.runs
        prior, prior_std = self.tuning.prior_mean(k), self.tuning.prior_std()
        pos_std, head_std, v_std, w_std = self.initial_std
        tick = self.tuning.encoder_tick_m
        x = np.zeros((k, PREFILTER_STATE.size))
        x[:, [X, Y]] = log.initial_pose[:2]
        x[:, [TD, TDS, TI, TIS]] = log.initial_pose[2]
        variance = np.zeros(PREFILTER_STATE.size)
        variance[[X, Y]] = pos_std**2
        variance[[TD, TDS, TI, TIS]] = head_std**2
        variance[V], variance[W], variance[VI] = v_std**2, w_std**2, v_std**2
        for name in _ESTIMATED:
            x[:, _I[name]] = prior[:, PARAMETER_INDEX[name]]
            variance[_I[name]] = prior_std[PARAMETER_INDEX[name]] ** 2
        p0 = np.diag(variance)
        for a, b in ((TD, TDS), (TI, TIS)):  # start and end heading are the same at the start
            p0[a, b] = p0[b, a] = head_std**2
        phases = initial_covariance(PREFILTER_STATE, np.zeros(0), np.zeros(0), tick)[_PHASES]
        p0[_PHASES[:, None], _PHASES[None, :]] = phases[:, _PHASES]
        return Belief(
            mean=x,
            covariance=np.broadcast_to(p0, (k, *p0.shape)).copy(),
            extra={
                "prior": prior,
                "nominal_track_width_m": inputs.nominal_track_width_m,
                "weights": np.full((k, 2), 0.5),  # (heading, speed) weights of the last fusion
            },
        )

    def predict(self, belief: Belief, interval: Interval, navigation: None) -> PrefilterContext:
        """Both filters' time updates over the interval (no coupling between them)."""
        readings = self.interval_readings(belief, interval)
        x, k, dt = belief.mean, belief.mean.shape[0], readings.duration
        prior = belief.extra["prior"]
        gyro_ok, accel_ok = readings.gyro_available, readings.accel_available
        f = np.broadcast_to(np.eye(15), (k, 15, 15)).copy()
        f[:, TDS, :] = 0.0
        f[:, TDS, TD] = 1.0  # θ_D,s ← θ_D (θ_D advances after the update)
        f[:, TIS, :] = 0.0
        f[:, TIS, TI] = 1.0
        f[:, TI, BG] = np.where(gyro_ok, dt, 0.0)
        f[:, VI, BA] = np.where(accel_ok, dt, 0.0)
        q = np.zeros((k, 15, 15))
        walk = self.tuning.random_walk()
        q[:, V, V] = self.acceleration**2 * dt
        q[:, W, W] = self.angular_acceleration**2 * dt
        q[:, TI, TI] = np.where(
            gyro_ok, self.tuning.gyro_noise_density**2 * dt, (self.gyro_outage_rate * dt) ** 2
        )
        q[:, BG, BG] = walk[PARAMETER_INDEX["b_gyro"]] ** 2 * dt
        q[:, BC, BC] = walk[PARAMETER_INDEX["b_compass"]] ** 2 * dt
        q[:, VI, VI] = np.where(
            accel_ok,
            self.tuning.accel_noise_density**2 * dt,
            (self.accelerometer_outage * dt) ** 2,
        )
        q[:, BA, BA] = walk[PARAMETER_INDEX["b_acc_x"]] ** 2 * dt
        f, q = with_count_phases(f, q, interval.block, self.tuning.encoder_tick_m)
        mean = np.einsum("kij,kj->ki", f, x)
        gyro_scale = 1.0 + prior[:, PARAMETER_INDEX["s_gyro"]]
        accel_scale = 1.0 + prior[:, PARAMETER_INDEX["s_acc_x"]]
        mean[:, TI] += np.where(gyro_ok, gyro_scale * readings.gyro_rate * dt, 0.0)
        mean[:, VI] += np.where(accel_ok, accel_scale * readings.accel_x * dt, 0.0)
        belief.mean, belief.covariance = self.filter_settings.backend.predict(
            x, belief.covariance, f, q, propagated_mean=mean
        )
        return PrefilterContext(
            block=interval.block,
            readings=readings,
            state=belief.mean,
            covariance=belief.covariance,
            nominal_track_width_m=belief.extra["nominal_track_width_m"],
        )

    def _update(self, belief: Belief, rows: MeasurementRows) -> UpdateResult:
        """The joint Schmidt update (consider states: the wheel calibration)."""
        return self.filter_settings.backend.update(
            belief.mean,
            belief.covariance,
            rows.innovation,
            rows.jacobian,
            rows.noise_covariance(),
            predicted_measurement=np.zeros_like(rows.innovation),
            consider=_CONSIDER,
        )

    def correct(
        self, belief: Belief, interval: Interval, context: PrefilterContext, output: Output
    ) -> None:
        """Advance the dead-reckoning heading, fuse the two filters' outputs, move the position."""
        dt = context.readings.duration
        k = belief.mean.shape[0]
        step = np.broadcast_to(np.asarray(dt, dtype=np.float64), (k,))
        # θ_D ← θ_D,s + ω ΔT: A = I but for row θ_D, so A P Aᵀ is one row and one column operation
        mean, covariance = _linear_map(belief.mean, belief.covariance, TD, {TDS: 1.0, W: step})
        previous = belief.extra["weights"]
        weights = np.stack(
            [
                _weight(covariance, TD, TI),
                _weight(covariance, V, VI),
            ],
            axis=1,
        )
        heading_start = _fused(mean, previous[:, 0], TDS, TIS)
        heading_end = _fused(mean, weights[:, 0], TD, TI)
        speed = _fused(mean, weights[:, 1], V, VI)
        distance, turn = speed * dt, heading_end - heading_start
        d_dist, d_heading, d_turn = arc_displacement_jacobian(distance, heading_start, turn)
        # the position's Jacobian: I but for rows x, y, each with these six columns
        move = {}
        for column, weight in ((V, weights[:, 1]), (VI, 1.0 - weights[:, 1])):
            move[column] = d_dist * (dt * weight)[:, None]
        for column, weight in ((TDS, previous[:, 0]), (TIS, 1.0 - previous[:, 0])):
            move[column] = (d_heading - d_turn) * weight[:, None]
        for column, weight in ((TD, weights[:, 0]), (TI, 1.0 - weights[:, 0])):
            move[column] = d_turn * weight[:, None]
        mean[:, :2] += arc_displacement(distance, heading_start, turn)
        belief.mean = mean
        belief.covariance = _position_step_covariance(covariance, move)
        belief.extra["weights"] = weights
        readings = context.readings
        output.pose[:, interval.index] = np.stack(
            [mean[:, X], mean[:, Y], wrap_angle(heading_end)], axis=1
        )
        output.degraded[:, interval.index] = ~(readings.encoder_available & readings.gyro_available)

    def output_times(self, inputs: NavInputs, blocks: Sequence[slice]) -> np.ndarray:
        return np.array([inputs.time[s.stop - 1] for s in blocks])

    def output_pose_covariance(self, belief: Belief) -> np.ndarray:
        """Cov(x, y, θ_F) with θ_F = w θ_D + (1 − w) θ_I."""
        k = belief.mean.shape[0]
        t = np.zeros((k, 3, PREFILTER_STATE.size))
        t[:, 0, X] = t[:, 1, Y] = 1.0
        w = belief.extra["weights"][:, 0]
        t[:, 2, TD], t[:, 2, TI] = w, 1.0 - w
        return t @ belief.covariance @ np.swapaxes(t, 1, 2)

    def output_parameters(self, belief: Belief) -> tuple[np.ndarray, np.ndarray]:
        """The inertial biases as estimated, the consider calibration at its prior (with its
        prior variance), every other parameter at its prior mean with variance 0."""
        parameters = belief.extra["prior"].copy()
        variances = np.zeros_like(parameters)
        for name in _ESTIMATED:
            column = _I[name]
            parameters[:, PARAMETER_INDEX[name]] = belief.mean[:, column]
            variances[:, PARAMETER_INDEX[name]] = belief.covariance[:, column, column]
        return parameters, variances

    # ------------------------------------------------------------ the compiled loop
    def _call_compiled_loop(
        self, loops: ModuleType, shared: SharedArguments, belief: Belief
    ) -> tuple[np.ndarray, np.ndarray]:
        """:func:`fusion_arch.schemes.compiled.direct_prefilter_loop`."""
        extra = belief.extra
        prior = extra["prior"]
        walk = self.tuning.random_walk()
        consider = np.zeros(PREFILTER_STATE.size, dtype=np.bool_)
        consider[list(_CONSIDER)] = True
        (
            belief.mean,
            belief.covariance,
            extra["weights"],
            healthy,
            hits,
        ) = loops.direct_prefilter_loop(
            shared.log,
            shared.starts,
            shared.compass,
            loops.belief_arguments(belief, "weights", "prior"),
            float(extra["nominal_track_width_m"]),
            *loops.interval_mean_arguments(extra["interval_means"]),
            np.array(
                [
                    self.acceleration,
                    self.angular_acceleration,
                    self.tuning.gyro_noise_density,
                    self.gyro_outage_rate,
                    self.tuning.accel_noise_density,
                    self.accelerometer_outage,
                    walk[PARAMETER_INDEX["b_gyro"]],
                    walk[PARAMETER_INDEX["b_compass"]],
                    walk[PARAMETER_INDEX["b_acc_x"]],
                    phase_variance(self.tuning.encoder_tick_m),
                ],
                dtype=np.float64,
            ),
            contiguous(1.0 + prior[:, [PARAMETER_INDEX["s_gyro"], PARAMETER_INDEX["s_acc_x"]]].T),
            float(self.core_models[0].encoder_speed_std),
            np.array([self.core_models[1].variance, shared.threshold], dtype=np.float64),
            consider,
            np.array([[PARAMETER_INDEX[name], _I[name]] for name in _ESTIMATED], dtype=np.int64),
            shared.limits,
            shared.outputs,
            shared.records,
        )
        return healthy, hits


#: what :func:`fusion_arch.schemes.compiled.direct_prefilter_loop` writes again
DirectPrefilter.compiled_loop_hooks = (
    (IntervalMeansPlan, ("plan",)),
    (
        DirectPrefilter,
        (
            "start",
            "predict",
            "_update",
            "correct",
            "output_times",
            "output_pose_covariance",
            "output_parameters",
        ),
    ),
    (FilteringScheme, ("navigate", "filter_rows", "_gauss_markov_step", "finish")),
)


def _linear_map(
    mean: np.ndarray, covariance: np.ndarray, row: int, coefficients: dict[int, Any]
) -> tuple[np.ndarray, np.ndarray]:
    """(A x, A P Aᵀ) for A = I but row ``row`` = Σ_c a_c e_cᵀ (``coefficients`` c → a_c, scalars
    or (K,)): a row operation on P, then the same column operation — the dense product without
    its N³ work (equal to round-off: the dense sums only add exact zeros)."""
    k = mean.shape[0]
    a = {c: np.broadcast_to(np.asarray(v, dtype=np.float64), (k,)) for c, v in coefficients.items()}
    mean = mean.copy()
    mean[:, row] = sum(a[c] * mean[:, c] for c in a)
    rows = covariance.copy()
    rows[:, row, :] = sum(a[c][:, None] * covariance[:, c, :] for c in a)
    out = rows.copy()
    out[:, :, row] = sum(a[c][:, None] * rows[:, :, c] for c in a)
    return mean, out


def _position_step_covariance(covariance: np.ndarray, move: dict[int, np.ndarray]) -> np.ndarray:
    """M P Mᵀ for the position step's Jacobian M = I + m on rows x, y (``move``: column c →
    (K, 2) column c of m): (I + m) P (I + m)ᵀ as two thin products, rows then columns, instead of
    two N³ ones (equal to round-off)."""
    k, n = covariance.shape[:2]
    m = np.zeros((k, 2, n))
    for column, coefficients in move.items():
        m[:, :, column] = coefficients
    out = covariance.copy()
    out[:, X : Y + 1, :] += m @ covariance
    out[:, :, X : Y + 1] += out @ np.swapaxes(m, 1, 2)
    return out


def _weight(covariance: np.ndarray, first: int, second: int) -> np.ndarray:
    """(K,) weight of ``first`` in the fusion of two independent estimates: P₂₂/(P₁₁ + P₂₂)."""
    p1, p2 = covariance[:, first, first], covariance[:, second, second]
    return p2 / np.maximum(p1 + p2, 1e-300)


def _fused(mean: np.ndarray, weight: np.ndarray, first: int, second: int) -> np.ndarray:
    return weight * mean[:, first] + (1.0 - weight) * mean[:, second]
