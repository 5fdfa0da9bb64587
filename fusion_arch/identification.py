"""Noise identification from a log's own sensors: the ``tuning=identified`` of a recorded log.

A filter run on a robot nobody characterised must not assume a simulated sensor grade's noise.
:func:`identify_tuning` estimates what the filter assumes from the :class:`~fusion_arch.log.SensorLog`
alone — the streams, their timestamps and the declared nominal track width. It never reads the
log's truth or reference (the project's data-flow rule), so it applies unchanged to logs of robots
it has never seen. Every figure comes with the method that produced it
(:attr:`Identification.notes`), and figures the log cannot show fall back to stated, documented
defaults (:class:`IdentificationSettings`), never to a simulated grade.

Methods (T: a stream's median sample period [s]):

* **Stationary segments.** The robot stands still where every wheel speed, averaged over
  ``stationary_window_s``, is below ``stationary_speed_m_per_s`` for at least ``min_stationary_s``; ``stationary_margin_s`` is cut
  from both ends (start and stop transients). Stationary segments are split at timestamp gaps
  longer than 1.5 T, so every segment is uniformly sampled.
* **Gyro and accelerometer (stationary segments).** Bias: the mean reading (correction form
  ``corrected = raw + b``, so the prior mean of b is minus the mean) — for the gyro, of the first
  segment: the prior is the bias at the start. Angle / velocity random walk
  N from the overlapping Allan deviation σ(τ) (IEEE Std 952-1997 Annex C; El-Sheimy, Hou & Niu,
  IEEE Trans. Instrum. Meas. 57(1), 2008; :mod:`fusion_arch.sensors.allan`): on the slope −½ of
  white rate noise σ(τ) = N/√τ, so N is the geometric mean of σ(τ)·√τ for τ ≤ ``allan_tau_max_s``
  (IEEE 952 reads N at τ = 1 s). Rate random walk K (σ(τ) = K√(τ/3), slope +½): stationary
  segments of a real log are usually too short to show the slope, so K is the largest of three
  figures: the Allan variance at the longest τ (≤ 1/8 of the longest segment, so a few degrees
  of freedom) in excess of the white part N²/τ; the bias change between separate stationary
  segments, |Δb|/√Δt; and the bias estimate's own uncertainty N/√T_still spread over the log's
  duration (the bias may drift over the log by as much as it is uncertain). Without stationary
  segments: N from the robust std of second differences (below) and the fallbacks.
* **Accelerometer against the odometry.** Slopes, vibration and bias wander that white noise does
  not show make a real robot's accelerometer disagree with its wheels: d(t) = ∫(a − a_odo) dt with
  a_odo = dv/dt (forward) or v·ω (lateral, a robot that does not slide sideways) is a velocity
  error whose structure function (as for the compass below) sizes the accelerometer-bias random
  walk; without standstill, its mean slope is the bias prior's mean.
* **Accelerometer noise while moving.** A robot's wheels and motors shake its accelerometer only
  while it drives, so standstill segments understate the noise a filter meets. The lateral
  residual r = a_y − v·ω (the centripetal acceleration of a robot that does not slide sideways:
  v from the wheels, ω the bias-corrected gyro, both interpolated to the accelerometer's times)
  over the samples where the robot moves, about its median (the bias and a lever arm's offset),
  has the std σ_m of the white per-sample noise the filter must assume there (slip and a lever
  arm add to it, as they add to the filter's residuals); the accelerometer's per-sample noise is
  the larger of σ_m and the stationary figure, on both axes (one noise figure per sensor). It is
  the variance, not a robust spread, because vibration is not a rare outlier: a Kalman filter
  weighs by variance. In simulation (no vibration) σ_m is within 10 % of the grade's white noise.
* **Robust per-sample noise.** For white noise of std σ the second difference
  x[i+1] − 2x[i] + x[i−1] has std √6·σ; the signal's own second difference is small at the
  sensor rate. σ = 1.4826·MAD / √6 (MAD: median absolute deviation, Rousseeuw & Croux, JASA
  88(424), 1993) over samples where the robot moves, which ignores rare spikes and is not fooled
  by the exact zeros of a wheel at rest.
* **Encoder speed noise** [m/s per sample] is the larger of two figures. (a) The white part, from
  the second differences of each wheel speed while moving (taken at the log's own rate, so tick
  quantisation of a raw counter shows as the noise it is at that rate; tick errors telescope, so
  for a pure tick counter this reads √(20/12)/√6 · ℓ/T ≈ 0.53 ℓ/T against the true per-sample
  std ℓ/(T√6) ≈ 0.41 ℓ/T — 29 % conservative — and the identified tuning has no tick model,
  count_length 0). (b) The effective part
  seen by the gyro: over windows of ``consistency_window_s``, the mean encoder yaw rate
  (v_R − v_L)/b against the mean bias-corrected gyro rate, fitted as ω_g ≈ k·ω_e + c·v/b (k the
  track ratio below, c the differential wheel-scale error, which the filter estimates as s_left
  and s_right and which is therefore not noise); the residual's variance minus the gyro's own share N²/W, expressed as the white
  per-sample wheel noise that integrates to it over the window: σ² = (b²/2)·W/T·(var − N²/W),
  the largest over windows W doubling from ``consistency_window_s`` to
  ``consistency_max_window_s`` (errors correlated over seconds need more white noise than the
  shortest window shows; a filter assuming white noise must cover every scale it averages over).
  (b) holds slip and the odometry model's errors, which is what a filter must allow for on a real
  robot.
* **Effective track width** (skid steer; Mandow et al., "Experimental kinematics for wheeled
  skid-steer mobile robots", IROS 2007, measured effective track widths up to twice the
  geometric one): k from that fit over the moving windows (k = 1 unless at least three windows'
  gyro rate turns faster than ``turning_rate_rad_per_s``), done as the least-squares fit
  ω_e ≈ ω_g/k − (c/k)·v/b with the gyro as the regressor: its rate noise is orders of magnitude
  below the wheels', and the wheels' noise in the regressor would bias k towards 0 (regression
  dilution, Fuller 1987, *Measurement Error Models*: with 0.1 m/s wheel noise per 10 Hz sample
  on the held-out-like skid steer, s_track came out +0.73 too large, and the Jackal bag's 3.38
  fell to 1.08 when the fit was turned round). So the prior mean of s_track (true track =
  (1 + s_track)·b_nominal) is 1/k − 1; its std is ``track_scale_std_min`` or ``track_scale_std_relative``·|s_track|,
  whichever is larger (the effective track of a skid steer varies with ground and turn radius).
  A log with no sensor besides the wheels cannot observe any wheel scale: their prior std is 0
  (not estimated), since a filter would otherwise move them with nothing but its prior.
  The gyro's own scale error (1–2 %) is absorbed in this ratio.
* **Compass** (with a gyro): the disagreement d(t) = compass − (initial heading + ∫ corrected
  gyro), unwrapped. White compass noise: consecutive differences have variance 2σ_c² + N²Δt, so
  σ_c² = (robust var(Δd) − N²Δt)/2. Everything slower is in the structure function D(τ), the
  variance of d(t+τ) − d(t) over lags up to a quarter of the span, which holds two kinds of
  source (:func:`heading_disagreement_terms`): the gyro's, which grow without bound — the bias
  the constant correction missed (β²τ²) and the bias random walk (K²τ³/3) — and the compass's
  own disturbance, which saturates: a magnetic deflection is bounded, so b_compass is a
  first-order Gauss–Markov process (``parameter_correlation_time_s['b_compass']``; the coloured
  compass disturbance of issue 9) with structure function 2σ_d²(1 − e^(−τ/T)) and driving
  density q_GM = σ_d·√(2/T) (``parameter_random_walk['b_compass']``). The three are fitted
  together; with no saturating part the compass gets no Gauss–Markov state. The gyro's bias
  walk becomes the larger of the standstill figure and what the disagreement shows
  (:meth:`HeadingDisagreement.gyro_walk_bound`): standstills seldom last long enough for the
  Allan slope +½, and the compass watches the gyro for the whole log. Read as one saturating
  disturbance, as before, a drifting gyro (5e-5 rad/s/√s on ``parking_lot_tour`` with the
  parked cars removed, a clean compass) was taken for a compass bias of 5–10° wandering over a
  minute; the filters let the compass go and followed the gyro (indirect_feedback position RMSE
  1.60 m against the truth, 4 runs; 0.57 m with the fit). The prior of b_compass: mean
  −median d over the first ``compass_bias_window_s`` (mounting, declination and the frame's
  heading offset), std the robust spread of d, at least ``compass_bias_std_min_rad``.
  D(τ) is read robustly: the squared median of the increments d(t+τ) − d(t) plus the squared
  scaled median absolute deviation about it (Hampel 1974, JASA 69: 383–393; E x² itself for
  Gaussian increments, so a stationary disturbance gets the same figure as from the mean, and
  about the median, so a missed gyro bias's mean increment βτ is not inflated). Magnetic
  disturbances are intermittent — large beside a parked car or a steel door, nothing in
  between — and the mean of squares is then the few disturbed stretches': on
  ``parking_lot_tour`` (runs 0–2) it sized σ_d at 10.5–12.5° with T = 31–63 s, and the filters'
  heading followed the gyro's drift between the cars. The median sizes the process on the
  typical stretch; the deflections beyond it are what the compass gate and the Gauss–Markov
  state meet.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from fusion_arch.log import SensorLog, Stream
from fusion_arch.sensors.allan import overlapping_allan_deviation
from fusion_arch.sensors.base import NoiseSpec, ParameterPrior
from fusion_arch.tuning import Tuning

__all__ = [
    "Identification",
    "IdentificationSettings",
    "allan_random_walks",
    "identify_tuning",
    "robust_white_std",
    "stationary_intervals",
]

#: 1 / Φ⁻¹(3/4): MAD to standard deviation of a normal distribution.
MAD_TO_STD = 1.482602218505602


@dataclass(frozen=True)
class IdentificationSettings:
    """What identification assumes about robots in general (never about one log).

    Units in the names. The defaults are physical, not fitted: a robot moving slower than
    1 cm/s is standing still for odometry; 2 s of standing gives ≥ 100 gyro samples at 50 Hz;
    wheel radii of rubber tyres differ by up to a few percent with load and pressure
    (Borenstein & Feng, IEEE Trans. Robot. Autom. 12(6), 1996: UMBmark); MEMS gyro sensitivity
    and accelerometer scale are specified to 1–3 % (ADXRS620, ADXL203 datasheets). The fallbacks
    are used only when the log cannot show the figure and are those of consumer MEMS parts:
    turn-on gyro bias 0.5 °/s, gyro ARW 0.3 °/√s, accelerometer bias 0.1 m/s² (10 mg),
    accelerometer VRW 0.003 m/s/√s (300 µg/√Hz).
    """

    stationary_speed_m_per_s: float = 0.01
    min_stationary_s: float = 2.0
    stationary_margin_s: float = 0.25
    stationary_window_s: float = 0.5
    allan_tau_max_s: float = 1.0
    turning_rate_rad_per_s: float = 0.1
    consistency_window_s: float = 0.5
    consistency_max_window_s: float = 8.0
    wheel_scale_std: float = 0.03
    track_scale_std_min: float = 0.05
    track_scale_std_relative: float = 0.25
    gyro_scale_std: float = 0.02
    accel_scale_std: float = 0.02
    compass_bias_window_s: float = 10.0
    compass_bias_std_min_rad: float = 0.035
    fallback_gyro_bias_std_rad_per_s: float = 8.7e-3
    fallback_gyro_arw_rad_per_sqrt_s: float = 5.2e-3
    fallback_accel_bias_std_m_per_s2: float = 0.1
    fallback_accel_vrw_m_per_s_per_sqrt_s: float = 3.0e-3

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise ValueError(
                    f"identification.{f.name} must be a positive number, got {value!r}"
                )

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any] | None) -> IdentificationSettings:
        values = dict(values or {})
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(
                f"unknown identification settings {unknown}; allowed: {', '.join(sorted(known))}"
            )
        return cls(**{k: float(v) for k, v in values.items()})


@dataclass(frozen=True)
class Identification:
    """The identified tuning and how each figure was obtained (``notes``: figure → method text;
    ``figures``: the numbers, units in their names)."""

    tuning: Tuning
    figures: dict[str, float] = field(default_factory=dict)
    notes: dict[str, str] = field(default_factory=dict)


# ---------------------------------------------------------------------------- building blocks
def _period(t: np.ndarray) -> float:
    return float(np.median(np.diff(t))) if t.size > 1 else float("nan")


def stationary_intervals(
    encoders: Stream,
    speed_m_per_s: float,
    min_duration_s: float,
    margin_s: float,
    window_s: float = 0.5,
) -> list[tuple[float, float]]:
    """[(t_start, t_end)] [s] where every wheel speed of run 0, averaged over ``window_s``
    (centred; the average of white speed noise shrinks with √n, standing still does not), is below
    ``speed_m_per_s`` for at least ``min_duration_s`` after cutting ``margin_s`` at both ends."""
    t = np.asarray(encoders.t, dtype=float)
    v = np.asarray(encoders.values[0], dtype=float)
    finite = np.all(np.isfinite(v), axis=1)
    n = max(round(window_s / _period(t)), 1) if t.size > 1 else 1
    kernel = np.ones(n)
    filled = np.where(finite[:, None], v, 0.0)
    counts = np.convolve(finite.astype(float), kernel, mode="same")
    with np.errstate(invalid="ignore", divide="ignore"):
        means = (
            np.stack(
                [np.convolve(filled[:, j], kernel, mode="same") for j in range(v.shape[1])], axis=1
            )
            / np.maximum(counts, 1.0)[:, None]
        )
    # a dropped sample (NaN) does not end a stationary segment; its neighbours decide
    still = (counts >= 0.5 * n) & np.all(np.abs(means) < speed_m_per_s, axis=1)
    intervals: list[tuple[float, float]] = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], still.astype(np.int8), [0]])))
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        t0, t1 = t[start] + margin_s, t[stop - 1] - margin_s
        if t1 - t0 >= min_duration_s:
            intervals.append((float(t0), float(t1)))
    return intervals


def _segments(stream: Stream, intervals: list[tuple[float, float]]) -> list[np.ndarray]:
    """Uniformly sampled pieces (n, d) of run 0 inside ``intervals``, split at gaps > 1.5 T."""
    t = np.asarray(stream.t, dtype=float)
    values = np.asarray(stream.values[0], dtype=float)
    period = _period(t)
    pieces: list[np.ndarray] = []
    for t0, t1 in intervals:
        inside = (t >= t0) & (t <= t1) & np.all(np.isfinite(values), axis=1)
        index = np.flatnonzero(inside)
        if index.size < 3:
            continue
        breaks = np.flatnonzero(np.diff(t[index]) > 1.5 * period) + 1
        for part in np.split(index, breaks):
            if part.size >= 3:
                pieces.append(values[part])
    return pieces


def robust_white_std(x: np.ndarray) -> float:
    """Per-sample std of white noise on a smooth signal: 1.4826·MAD(second difference)/√6."""
    x = np.asarray(x, dtype=float)
    if x.size < 3:
        return float("nan")
    d2 = x[2:] - 2.0 * x[1:-1] + x[:-2]
    d2 = d2[np.isfinite(d2)]
    if d2.size == 0:
        return float("nan")
    return float(MAD_TO_STD * np.median(np.abs(d2 - np.median(d2))) / np.sqrt(6.0))


def allan_random_walks(
    segments: list[np.ndarray], period_s: float, tau_max_s: float, detect: bool = True
) -> tuple[float, float, float]:
    """(N [unit·√s], K [unit/√s], longest τ [s]) of stationary rate segments (n,).

    K is read from the Allan variance at the longest τ less the white part N²/τ, where that
    excess exceeds two standard deviations of the estimate (else 0: white noise and scatter
    explain it). ``detect=False`` keeps any excess (a conservative upper figure: the
    accelerometer's, whose bias prior must cover its drift between stationary segments).

    Each segment's overlapping Allan variance is weighted by its number of terms (n + 1 − 2m)
    at every cluster size m it allows (module doc for N and K)."""
    lengths = [s.size for s in segments]
    # at most 1/8 of the longest segment: ≥ 8 clusters' worth of terms at the longest τ, so
    # its Allan variance has a few degrees of freedom (IEEE Std 952 Annex C, confidence)
    largest = max(lengths) // 8
    if largest < 1:
        return float("nan"), float("nan"), float("nan")
    sizes = np.unique(np.round(np.logspace(0.0, np.log10(largest), 30)).astype(np.int64))
    total = np.zeros(sizes.size)
    weight = np.zeros(sizes.size)
    for segment in segments:
        usable = sizes[2 * sizes <= segment.size]
        if usable.size == 0:
            continue
        _, deviation = overlapping_allan_deviation(segment, period_s, usable)
        terms = segment.size + 1 - 2 * usable
        total[: usable.size] += deviation**2 * terms
        weight[: usable.size] += terms
    ok = weight > 0
    taus = sizes[ok] * period_s
    adev = np.sqrt(total[ok] / weight[ok])
    short = taus <= max(tau_max_s, taus[0])
    n = float(np.exp(np.mean(np.log(np.maximum(adev[short] * np.sqrt(taus[short]), 1e-300)))))
    # the excess counts only where it is beyond the estimate's own scatter (a detection test):
    # two standard deviations of the Allan variance, √(2/edf) of it, with the equivalent degrees
    # of freedom of white rate noise edf ≈ 3(n − 1)/(2m) − 2(n − 2)/n summed over the segments
    # (Howe, Allan & Barnes 1981, Proc. 35th Freq. Control Symp.; IEEE Std 952 Annex C) — with a
    # minute of standstill an untested excess read a bias random walk 20× the truth from
    # scatter alone
    m = int(sizes[ok][-1])
    edf = sum(
        max(3.0 * (n_i - 1) / (2.0 * m) - 2.0 * (n_i - 2) / n_i, 0.0)
        for n_i in lengths
        if 2 * m <= n_i
    )
    avar = adev[-1] ** 2
    scatter = 2.0 * avar * np.sqrt(2.0 / edf) if edf > 0 else avar
    excess = avar - n**2 / taus[-1]
    if detect and excess <= scatter:
        excess = 0.0
    excess = max(excess, 0.0)
    k = float(np.sqrt(3.0 * excess / taus[-1]))
    return n, k, float(taus[-1])


def _window_means(t: np.ndarray, x: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Mean of x (n,) over [edges[i], edges[i+1]) (NaN where a window is empty)."""
    ok = np.isfinite(x)
    index = np.searchsorted(edges, t[ok], side="right") - 1
    inside = (index >= 0) & (index < edges.size - 1)
    sums = np.bincount(index[inside], weights=x[ok][inside], minlength=edges.size - 1)
    counts = np.bincount(index[inside], minlength=edges.size - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)


def _log_lags(span: float, period: float, samples: int, count: int) -> np.ndarray:
    """Lags in samples, ``count`` log-spaced from one sample to a quarter of ``span`` [s] (at
    least one period), fewer than ``samples``: where a structure function is read."""
    lags = np.unique(np.round(np.logspace(0.0, np.log10(max(span / 4.0, period) / period), count)))
    return lags[(lags >= 1) & (lags < samples)].astype(np.int64)


def structure_walk(
    t: np.ndarray,
    d: np.ndarray,
    white_var: float,
    white_density2: float,
    robust: bool = False,
) -> tuple[float, float]:
    """(q [unit/√s], τ_d [s]) of a disagreement signal d(t) between two sensors of one quantity.

    D(τ) = mean (d(t+τ) − d(t))² over lags τ from one sample to a quarter of the span, τ_d where D
    first reaches 90 % of its largest value (the disturbance has decorrelated), and the random
    walk that reaches the excess over the white parts in τ_d:
    q² = (D(τ_d) − 2·white_var − white_density2·τ_d) / τ_d (0 if white noise explains it).
    ``robust``: D(τ) = (1.4826 · median |d(t+τ) − d(t)|)² instead, equal to the mean for Gaussian
    increments but the typical stretch's for an intermittent disturbance."""
    period = _period(t)
    span = float(t[-1] - t[0])
    if not (np.isfinite(period) and period > 0) or t.size < 5:
        return 0.0, float("nan")
    lags = _log_lags(span, period, t.size, 25)
    if lags.size == 0:
        return 0.0, float("nan")
    if robust:
        # the squared median absolute deviation about zero: the variance for Gaussian increments
        structure = np.array([(MAD_TO_STD * np.median(np.abs(d[m:] - d[:-m]))) ** 2 for m in lags])
    else:
        structure = np.array([np.mean((d[m:] - d[:-m]) ** 2) for m in lags])
    taus = lags * period
    first = int(np.flatnonzero(structure >= 0.9 * structure.max())[0])
    tau_d = float(taus[first])
    excess = structure[first] - 2.0 * white_var - white_density2 * tau_d
    return float(np.sqrt(max(excess, 0.0) / tau_d)), tau_d


@dataclass(frozen=True)
class HeadingDisagreement:
    """The terms of the compass − integrated-gyro disagreement's structure function
    (:func:`heading_disagreement_terms`): ``residual_bias`` β [rad/s], the gyro bias the
    constant correction missed on average; ``gyro_walk`` K [rad/s/√s], the gyro's bias random
    walk; ``disturbance_std`` σ_d [rad] and ``correlation_s`` T [s] of the compass's
    Gauss–Markov disturbance (σ_d = 0: none); ``span_s`` [s] the span of d(t); ``lags`` how
    many lags D(τ) was read at (0: too short)."""

    residual_bias: float
    gyro_walk: float
    disturbance_std: float
    correlation_s: float
    span_s: float
    lags: int

    @classmethod
    def none(cls, span_s: float = 0.0) -> HeadingDisagreement:
        """No term read: a log too short, or without the streams to read it."""
        return cls(0.0, 0.0, 0.0, float("nan"), span_s, 0)

    def gyro_walk_bound(self, bias_prior_std: float) -> float:
        """K [rad/s/√s] the log shows at least: the τ³ term's K, or the walk that explains the
        residual bias beyond the start bias's own uncertainty σ_b0 (a random walk from the start
        is off by K²t on average, K²·S/2 over the span S: E β² = σ_b0² + K²S/2). A point
        estimate from one path, not a guaranteed lower bound: over eight 10-minute paths
        (tests/test_identification.py) its median is within 2× of K and none falls below
        0.5 K, where each figure alone often reads 0; one log's β² exceeds 4 σ_b0² about one
        time in twenty (χ²₁), and then K reads ≈ σ_b0·√(6/S) too high."""
        if self.span_s <= 0:
            return self.gyro_walk
        excess = max(self.residual_bias**2 - bias_prior_std**2, 0.0)
        return max(self.gyro_walk, float(np.sqrt(excess / (self.span_s / 2.0))))


def _robust_mean_square(x: np.ndarray) -> float:
    """E x² read robustly: the squared median plus the squared scaled median absolute deviation
    about it (E x² = (E x)² + var x). About zero instead, as :func:`structure_walk` reads it,
    the MAD of increments with a mean — a missed gyro bias makes d(t+τ) − d(t) ≈ βτ — grows to
    1.4826² ≈ 2.2 × β²τ² at long lags from about 1 × at short ones, which a fit reads as a bias
    random walk K²τ³/3 that is not there."""
    centre = float(np.median(x))
    spread = MAD_TO_STD * float(np.median(np.abs(x - centre)))
    return centre**2 + spread**2


def heading_disagreement_terms(
    t: np.ndarray, d: np.ndarray, white_var: float, white_density2: float
) -> HeadingDisagreement:
    """Split the structure function of d(t) = compass − integrated gyro into its sources.

    d(t+τ) − d(t) holds the compass's white noise (2σ_c²), the gyro's angle random walk (N²τ),
    the gyro bias the correction missed (β·τ, variance β²τ², β² averaged over the log), the gyro's
    bias random walk (∫₀^τ K·W(u) du, variance K²τ³/3; Maybeck 1979, *Stochastic Models,
    Estimation and Control* vol. 1, §4.6) and the compass's own slow disturbance, a first-order
    Gauss–Markov process (2σ_d²(1 − e^(−τ/T))). So

        D(τ) − 2σ_c² − N²τ = β²·τ² + K²·τ³/3 + σ_d²·2(1 − e^(−τ/T)),

    fitted with non-negative coefficients (scipy.optimize.nnls) in relative terms (each lag's
    row divided by D(τ), which spans decades) for each T on a log grid from the sample period to
    half the span; the T of the smallest residual is kept. The gyro's terms grow without bound
    and the disturbance's saturates, which is what separates them: read as one saturating
    disturbance (:func:`structure_walk`), a drifting gyro's τ³ growth was taken for a compass
    bias of 5–10° wandering over a minute (``parking_lot_tour`` without parked cars, whose
    compass has no disturbance at all), and the filters let the compass go and followed the gyro.
    D(τ) is read robustly (:func:`_robust_mean_square`): the median and the scaled median
    absolute deviation about it of the increments, for the reason :func:`structure_walk` reads
    it robustly (intermittent disturbances)."""
    from scipy.optimize import nnls

    period = _period(t)
    span = float(t[-1] - t[0]) if t.size else 0.0
    none = HeadingDisagreement.none(span)
    if not (np.isfinite(period) and period > 0) or t.size < 5 or span <= 4.0 * period:
        return none
    lags = _log_lags(span, period, t.size, 30)
    if lags.size < 4:
        return none
    structure = np.array([_robust_mean_square(d[m:] - d[:-m]) for m in lags])
    tau = lags * period
    weight = 1.0 / np.maximum(structure, 1e-30)
    target = (structure - 2.0 * white_var - white_density2 * tau) * weight
    growing = np.stack([tau**2, tau**3 / 3.0], axis=1) * weight[:, None]
    best: tuple[float, np.ndarray, float] | None = None
    for correlation in np.logspace(np.log10(period), np.log10(span / 2.0), 40):
        saturating = 2.0 * -np.expm1(-tau / correlation) * weight
        coefficients, residual = nnls(np.column_stack([growing, saturating]), target)
        if best is None or residual < best[0]:
            best = (float(residual), coefficients, float(correlation))
    assert best is not None
    _, (bias2, walk2, disturbance2), correlation = best
    return HeadingDisagreement(
        residual_bias=float(np.sqrt(bias2)),
        gyro_walk=float(np.sqrt(walk2)),
        disturbance_std=float(np.sqrt(disturbance2)),
        correlation_s=correlation if disturbance2 > 0 else float("nan"),
        span_s=span,
        lags=int(lags.size),
    )


# ---------------------------------------------------------------------------- identification
def identify_tuning(
    log: SensorLog,
    settings: IdentificationSettings | None = None,
    name: str = "identified",
) -> Identification:
    """The tuning of ``log`` from its own sensors (module doc); never reads truth or reference."""
    s = settings or IdentificationSettings()
    figures: dict[str, float] = {}
    notes: dict[str, str] = {}
    noise: dict[str, NoiseSpec] = {}
    priors: dict[str, ParameterPrior] = {}
    walk: dict[str, float] = {}
    correlation: dict[str, float] = {}
    b_nominal = float(log.nominal_track_width_m)
    duration = max(float(st.t[-1] - st.t[0]) for st in log.streams.values() if st.t.size > 1)

    intervals: list[tuple[float, float]] = []
    if log.has("encoders"):
        intervals = stationary_intervals(
            log.streams["encoders"],
            s.stationary_speed_m_per_s,
            s.min_stationary_s,
            s.stationary_margin_s,
            s.stationary_window_s,
        )
    figures["stationary_s"] = float(sum(t1 - t0 for t0, t1 in intervals))
    figures["stationary_segments"] = float(len(intervals))
    notes["stationary_s"] = (
        f"every wheel below {s.stationary_speed_m_per_s:g} m/s for ≥ {s.min_stationary_s:g} s,"
        f" {s.stationary_margin_s:g} s cut at both ends"
    )

    # ---------------------------------------------------------------- gyro
    gyro_n = float("nan")
    gyro_bias = 0.0
    if log.has("gyro"):
        gyro = log.streams["gyro"]
        period = _period(gyro.t)
        pieces = [p[:, 0] for p in _segments(gyro, intervals)]
        if pieces and sum(p.size for p in pieces) >= 20:
            gyro_n, gyro_k, tau = allan_random_walks(pieces, period, s.allan_tau_max_s)
            gyro_k = max(
                gyro_k,
                _bias_steps(pieces, gyro, intervals),
                gyro_n / np.sqrt(figures["stationary_s"] * max(duration, 1.0)),
            )
            samples = np.concatenate(pieces)
            # the prior is the bias at the log's start: the first stationary segment's mean (a
            # later, longer one has drifted by then — 1.2 σ off on parking_lot_tour; the filter
            # meets that segment itself, as a standstill update), its std from that segment's
            # length and the random walk since the start
            first = pieces[0]
            first_t = intervals[0][0] if intervals else 0.0
            gyro_bias = float(np.mean(first))
            bias_std = float(
                np.sqrt(gyro_n**2 / (first.size * period) + gyro_k**2 * abs(first_t - gyro.t[0]))
            )
            notes["gyro_arw_rad_per_sqrt_s"] = (
                f"Allan deviation of {samples.size} stationary samples, τ ≤ {s.allan_tau_max_s:g} s"
            )
            notes["gyro_bias_walk_rad_per_s_per_sqrt_s"] = (
                f"largest of: Allan excess over white noise at τ = {tau:.3g} s, bias steps between"
                " stationary segments, and the bias estimate's own uncertainty over the log"
            )
            notes["gyro_bias_rad_per_s"] = "mean of the first stationary segment"
        else:
            moving = np.asarray(gyro.values[0, :, 0], dtype=float)
            gyro_n = max(
                robust_white_std(moving) * np.sqrt(period), s.fallback_gyro_arw_rad_per_sqrt_s
            )
            gyro_k = gyro_n / np.sqrt(max(duration, 1.0))
            bias_std = s.fallback_gyro_bias_std_rad_per_s
            notes["gyro_arw_rad_per_sqrt_s"] = (
                "no stationary segment: larger of the second-difference noise and the fallback"
            )
            notes["gyro_bias_rad_per_s"] = "no stationary segment: fallback prior, mean 0"
        noise["gyro"] = _white_spec(period, [gyro_n / np.sqrt(period)], [gyro_k])
        priors["s_gyro"] = ParameterPrior(0.0, s.gyro_scale_std)
        priors["b_gyro"] = ParameterPrior(-gyro_bias, bias_std)
        walk["b_gyro"] = float(gyro_k)
        figures.update(
            gyro_arw_rad_per_sqrt_s=gyro_n,
            gyro_bias_walk_rad_per_s_per_sqrt_s=float(gyro_k),
            gyro_bias_rad_per_s=gyro_bias,
            gyro_bias_std_rad_per_s=bias_std,
        )

    # ---------------------------------------------------------------- accelerometer
    if log.has("accelerometer"):
        acc = log.streams["accelerometer"]
        period = _period(acc.t)
        pieces = _segments(acc, intervals)
        per_axis_n, per_axis_k, biases, bias_stds = [], [], [], []
        for axis in range(2):
            axis_pieces = [p[:, axis] for p in pieces]
            if axis_pieces and sum(p.size for p in axis_pieces) >= 20:
                n, k, _ = allan_random_walks(axis_pieces, period, s.allan_tau_max_s, detect=False)
                k = max(k, n / np.sqrt(figures["stationary_s"] * max(duration, 1.0)))
                biases.append(float(np.mean(np.concatenate(axis_pieces))))
                bias_stds.append(float(np.sqrt(n**2 / figures["stationary_s"] + k**2 * duration)))
            else:
                series = np.asarray(acc.values[0, :, axis], dtype=float)
                n = max(
                    robust_white_std(series) * np.sqrt(period),
                    s.fallback_accel_vrw_m_per_s_per_sqrt_s,
                )
                k = n / np.sqrt(max(duration, 1.0))
                biases.append(0.0)
                bias_stds.append(s.fallback_accel_bias_std_m_per_s2)
            per_axis_n.append(n)
            per_axis_k.append(k)
        moving_std = _accel_moving_std(log, gyro_bias, s) if log.has("encoders") else float("nan")
        figures["accel_moving_std_m_per_s2"] = moving_std
        # its white density [m/s/√s]; 0 where the log cannot show it
        moving_n = moving_std * np.sqrt(period) if np.isfinite(moving_std) else 0.0
        if log.has("encoders"):
            # slopes, vibration and bias wander the white noise does not show: the disagreement
            # with the odometry's acceleration (forward: dv/dt; lateral: v·ω of a robot that does
            # not slide sideways)
            for axis in range(2):
                white = max(per_axis_n[axis], moving_n)
                offset, q, tau = _accel_vs_odometry(log, axis, gyro_bias, white)
                per_axis_k[axis] = max(per_axis_k[axis], q)
                label = "xy"[axis]
                figures[f"accel_{label}_walk_m_per_s2_per_sqrt_s"] = per_axis_k[axis]
                figures[f"accel_{label}_disturbance_time_s"] = tau
                if not pieces and np.isfinite(offset):
                    biases[axis] = offset
                    bias_stds[axis] = max(
                        bias_stds[axis], per_axis_k[axis] * np.sqrt(max(tau, 0.0))
                    )
            notes["accel_x_walk_m_per_s2_per_sqrt_s"] = (
                "largest of the Allan figure and the random walk that explains the disagreement"
                " of ∫a with the odometry speed (structure function); without standstill the"
                " bias prior is the mean disagreement, its std what the walk reaches in τ_d"
            )
        notes["accel_vrw_m_per_s_per_sqrt_s"] = (
            "Allan deviation of the stationary samples"
            if pieces
            else "no stationary segment: larger of the second-difference noise and the fallback"
        )
        if moving_n > max(per_axis_n):
            notes["accel_vrw_m_per_s_per_sqrt_s"] = (
                "std of the lateral residual a_y − v·ω while moving (larger than the "
                + notes["accel_vrw_m_per_s_per_sqrt_s"].lower()
                + ")"
            )
        vrw = max(*per_axis_n, moving_n)
        noise["accelerometer"] = _white_spec(
            period, [vrw / np.sqrt(period)] * 2, [max(per_axis_k)] * 2
        )
        for axis, label in enumerate(("x", "y")):
            priors[f"s_acc_{label}"] = ParameterPrior(0.0, s.accel_scale_std)
            priors[f"b_acc_{label}"] = ParameterPrior(-biases[axis], bias_stds[axis])
            walk[f"b_acc_{label}"] = float(per_axis_k[axis])
        figures.update(
            accel_vrw_m_per_s_per_sqrt_s=vrw,
            accel_bias_x_m_per_s2=biases[0],
            accel_bias_y_m_per_s2=biases[1],
        )

    # ---------------------------------------------------------------- encoders
    if log.has("encoders"):
        enc = log.streams["encoders"]
        period = _period(enc.t)
        v = np.asarray(enc.values[0], dtype=float)
        moving = np.any(np.abs(v) >= s.stationary_speed_m_per_s, axis=1)
        white = []
        for wheel in range(2):
            series = np.where(moving, v[:, wheel], np.nan)
            white.append(robust_white_std(series))
        white_std = float(np.nanmax(white)) if np.any(np.isfinite(white)) else 0.0
        white_std = 0.0 if not np.isfinite(white_std) else white_std
        figures["encoder_white_std_m_per_s"] = white_std
        notes["encoder_white_std_m_per_s"] = (
            "robust second differences of each wheel speed while moving, at the log's rate"
        )
        track_ratio = 1.0
        effective_std = 0.0
        if log.has("gyro"):
            track_ratio, effective_std, used = _track_and_consistency(
                log, s, gyro_bias, gyro_n, b_nominal, period
            )
            figures["track_ratio_windows"] = float(used)
        s_track = 1.0 / track_ratio - 1.0 if np.isfinite(track_ratio) and track_ratio > 0 else 0.0
        track_std = max(s.track_scale_std_min, s.track_scale_std_relative * abs(s_track))
        figures.update(
            s_track_mean=s_track,
            s_track_std=track_std,
            encoder_effective_std_m_per_s=effective_std,
        )
        notes["s_track_mean"] = (
            "gyro / encoder yaw-rate ratio over turning windows"
            if log.has("gyro")
            else "no gyro: nominal track width"
        )
        speed_std = max(white_std, effective_std)
        figures["encoder_speed_std_m_per_s"] = speed_std
        notes["encoder_speed_std_m_per_s"] = (
            "larger of the white noise and the gyro-consistency (effective) noise"
        )
        noise["encoders"] = _white_spec(period, [speed_std] * 2, [0.0, 0.0])
        aided = any(log.has(name) for name in log.streams if name != "encoders")
        if not aided:
            # nothing but the wheels: their scales are unobservable, and a filter that
            # "estimates" them from the wheels alone only moves them with its prior
            wheel_std = track_std = 0.0
            notes["s_left"] = "no sensor besides the wheels: wheel scales not estimated (std 0)"
        else:
            wheel_std = s.wheel_scale_std
        priors["s_left"] = ParameterPrior(0.0, wheel_std)
        priors["s_right"] = ParameterPrior(0.0, wheel_std)
        priors["s_track"] = ParameterPrior(s_track, track_std)
        figures["s_track_std"] = track_std

    # ---------------------------------------------------------------- compass
    if log.has("compass"):
        compass = log.streams["compass"]
        period = _period(compass.t)
        if log.has("gyro"):
            sigma_c, terms, mean_d, spread = _compass_vs_gyro(log, gyro_bias, gyro_n, s)
            notes["compass_std_rad"] = "consecutive differences of compass − integrated gyro"
            notes["compass_disturbance_std_rad"] = (
                "robust structure function of compass − integrated gyro, its saturating part"
                " (the growing parts are the gyro's)"
            )
        else:
            heading = np.unwrap(np.asarray(compass.values[0, :, 0], dtype=float))
            sigma_c, terms, mean_d, spread = (
                robust_white_std(heading),
                HeadingDisagreement.none(),
                0.0,
                s.compass_bias_std_min_rad,
            )
            notes["compass_std_rad"] = "no gyro: robust second differences of the heading"
        q = 0.0
        if terms.disturbance_std > 0 and np.isfinite(terms.correlation_s):
            q = terms.disturbance_std * float(np.sqrt(2.0 / terms.correlation_s))
            walk["b_compass"] = q
            correlation["b_compass"] = terms.correlation_s
            figures["compass_disturbance_time_s"] = terms.correlation_s
            notes["compass_bias_walk_rad_per_sqrt_s"] = (
                f"Gauss–Markov driving density σ_d·√(2/T), T = {terms.correlation_s:.3g} s"
            )
        noise["compass"] = _white_spec(period, [sigma_c], [q])
        priors["b_compass"] = ParameterPrior(-mean_d, max(spread, s.compass_bias_std_min_rad))
        gyro_walk = terms.gyro_walk_bound(priors["b_gyro"].std) if "b_gyro" in priors else 0.0
        if "b_gyro" in walk and gyro_walk > walk["b_gyro"]:
            # the compass sees the gyro's bias walk over the whole log, where standstills
            # seldom last long enough to show it (Allan slope +½)
            walk["b_gyro"] = gyro_walk
            gyro_noise = noise["gyro"]
            noise["gyro"] = _white_spec(
                gyro_noise.sample_period_s, list(gyro_noise.per_sample_std), [gyro_walk]
            )
            figures["gyro_bias_walk_rad_per_s_per_sqrt_s"] = gyro_walk
            notes["gyro_bias_walk_rad_per_s_per_sqrt_s"] = (
                "compass − integrated gyro: its τ³ growth, or the walk its residual bias needs"
                " (larger than the standstill figure)"
            )
        figures.update(
            compass_std_rad=sigma_c,
            compass_bias_walk_rad_per_sqrt_s=q,
            compass_disturbance_std_rad=terms.disturbance_std,
            compass_offset_rad=mean_d,
            gyro_walk_from_compass_rad_per_s_per_sqrt_s=gyro_walk,
            gyro_residual_bias_rad_per_s=terms.residual_bias,
        )

    tuning = Tuning(
        name=name,
        noise=noise,
        priors=priors,
        parameter_random_walk=walk,
        parameter_correlation_time_s=correlation,
    )
    return Identification(tuning=tuning, figures=figures, notes=notes)


def _white_spec(period: float, std: list[float], walk: list[float]) -> NoiseSpec:
    std_a = np.asarray(std, dtype=float)
    return NoiseSpec(
        sample_period_s=float(period),
        per_sample_std=std_a,
        white_std=std_a.copy(),
        bias_random_walk=np.asarray(walk, dtype=float),
    )


def _bias_steps(
    pieces: list[np.ndarray], stream: Stream, intervals: list[tuple[float, float]]
) -> float:
    """Largest |Δb|/√Δt between consecutive stationary segments (0 with one segment)."""
    if len(intervals) < 2:
        return 0.0
    means = []
    for t0, t1 in intervals:
        inside = (stream.t >= t0) & (stream.t <= t1)
        x = stream.values[0, inside, 0]
        x = x[np.isfinite(x)]
        if x.size:
            means.append((0.5 * (t0 + t1), float(np.mean(x))))
    steps = [
        abs(b1 - b0) / np.sqrt(t1 - t0)
        for (t0, b0), (t1, b1) in itertools.pairwise(means)
        if t1 > t0
    ]
    return float(max(steps, default=0.0))


def _track_and_consistency(
    log: SensorLog,
    s: IdentificationSettings,
    gyro_bias: float,
    gyro_n: float,
    b_nominal: float,
    encoder_period: float,
) -> tuple[float, float, int]:
    """(k = gyro/encoder yaw-rate ratio, effective wheel noise [m/s], turning windows used)."""
    enc, gyro = log.streams["encoders"], log.streams["gyro"]
    t0 = max(enc.t[0], gyro.t[0])
    t1 = min(enc.t[-1], gyro.t[-1])
    if t1 - t0 < 2 * s.consistency_window_s:
        return 1.0, 0.0, 0
    edges = np.arange(t0, t1, s.consistency_window_s)
    v = enc.values[0]
    w_enc = _window_means(enc.t, (v[:, 1] - v[:, 0]) / b_nominal, edges)
    w_gyro = _window_means(gyro.t, gyro.values[0, :, 0] - gyro_bias, edges)
    w_fwd = _window_means(enc.t, 0.5 * (v[:, 1] + v[:, 0]) / b_nominal, edges)
    ok = np.isfinite(w_enc) & np.isfinite(w_gyro) & np.isfinite(w_fwd)
    # turning by the gyro: the fit below has the gyro as its regressor, and windows chosen by the
    # noisy encoder rate (its response) would bias it
    turning = ok & (np.abs(w_gyro) > s.turning_rate_rad_per_s)
    moving = ok & (
        np.maximum(np.abs(w_enc), np.abs(w_fwd)) * b_nominal >= s.stationary_speed_m_per_s
    )
    if np.count_nonzero(moving) < 3:
        return 1.0, 0.0, int(np.count_nonzero(turning))
    if np.count_nonzero(turning) < 3:
        k = 1.0
        c = float(
            np.sum((w_gyro - w_enc)[moving] * w_fwd[moving])
            / max(np.sum(w_fwd[moving] ** 2), 1e-300)
        )
    else:
        # ω_g ≈ k ω_e + c v/b (k the track ratio, c the differential wheel-scale error), fitted
        # as ω_e ≈ a ω_g + d v/b with k = 1/a, c = −d k: the gyro, whose rate noise is orders of
        # magnitude below the wheels', is the regressor. Regressing the other way puts the
        # wheels' noise in the regressor and biases k towards 0 (regression dilution; errors in
        # variables, Fuller 1987, *Measurement Error Models*, §1.1): s_track was +0.73 too
        # large with 0.1 m/s wheel noise per 10 Hz sample (tests/test_identification.py).
        design = np.stack([w_gyro[moving], w_fwd[moving]], axis=1)
        (a, d), *_ = np.linalg.lstsq(design, w_enc[moving], rcond=None)
        if not (np.isfinite(a) and a > 0):
            return 1.0, 0.0, int(np.count_nonzero(turning))
        k = 1.0 / float(a)
        c = -float(d) * k
    # the white per-sample noise that covers the disagreement at every time scale from the base
    # window up to consistency_max_window_s (errors correlated over seconds — a skid steer's
    # turns, slip — need more white noise than the shortest window shows)
    effective = 0.0
    window = s.consistency_window_s
    while window <= s.consistency_max_window_s * (1 + 1e-9):
        edges_w = np.arange(t0, t1, window)
        if edges_w.size >= 6:
            we = _window_means(enc.t, (v[:, 1] - v[:, 0]) / b_nominal, edges_w)
            wg = _window_means(gyro.t, gyro.values[0, :, 0] - gyro_bias, edges_w)
            wf = _window_means(enc.t, 0.5 * (v[:, 1] + v[:, 0]) / b_nominal, edges_w)
            use = np.isfinite(we) & np.isfinite(wg) & np.isfinite(wf)
            use &= np.maximum(np.abs(we), np.abs(wf)) * b_nominal >= s.stationary_speed_m_per_s
            if np.count_nonzero(use) >= 5:
                residual = wg[use] - k * we[use] - c * wf[use]
                variance = float(np.mean(residual**2))
                gyro_share = (gyro_n**2 / window) if np.isfinite(gyro_n) else 0.0
                excess = max(variance - gyro_share, 0.0)
                effective = max(
                    effective,
                    float(np.sqrt((b_nominal / k) ** 2 / 2.0 * window / encoder_period * excess)),
                )
        window *= 2.0
    return k, effective, int(np.count_nonzero(turning))


def _odometry_at(log: SensorLog, t: np.ndarray, gyro_bias: float) -> tuple[np.ndarray, np.ndarray]:
    """(forward speed [m/s], yaw rate [rad/s]) at the times ``t``, interpolated over the finite
    samples: the mean wheel speed, and the bias-corrected gyro rate (the wheels' rate on the
    nominal track without a gyro)."""
    enc = log.streams["encoders"]
    v = np.asarray(enc.values[0], dtype=float)
    ok = np.all(np.isfinite(v), axis=1)
    forward = np.interp(t, enc.t[ok], 0.5 * (v[ok, 0] + v[ok, 1]))
    if log.has("gyro"):
        gyro = log.streams["gyro"]
        good = np.isfinite(gyro.values[0, :, 0])
        omega = np.interp(t, gyro.t[good], gyro.values[0, good, 0]) - gyro_bias
    else:
        omega = np.interp(t, enc.t[ok], (v[ok, 1] - v[ok, 0]) / float(log.nominal_track_width_m))
    return forward, omega


def _accel_vs_odometry(
    log: SensorLog, axis: int, gyro_bias: float, vrw: float
) -> tuple[float, float, float]:
    """(mean raw bias [m/s²], q [m/s²/√s], τ_d [s]) of one accelerometer axis against the odometry.

    d(t) = ∫ (a − a_odo) dt, with a_odo = dv/dt (x) or v·ω (y; ω from the gyro if there is one,
    else from the wheels), is a velocity error; its mean slope is the bias and its structure
    function the bias random walk (:func:`structure_walk`)."""
    acc, enc = log.streams["accelerometer"], log.streams["encoders"]
    ta = np.asarray(acc.t, dtype=float)
    a = np.asarray(acc.values[0, :, axis], dtype=float)
    te = np.asarray(enc.t, dtype=float)
    v = np.asarray(enc.values[0], dtype=float)
    ok_e = np.all(np.isfinite(v), axis=1)
    inside = (ta >= te[ok_e][0]) & (ta <= te[ok_e][-1]) & np.isfinite(a)
    if np.count_nonzero(inside) < 10:
        return float("nan"), 0.0, float("nan")
    ta, a = ta[inside], a[inside]
    forward, omega = _odometry_at(log, ta, gyro_bias)
    dt = np.diff(ta, prepend=ta[0] - _period(ta))
    if axis == 0:
        d = np.cumsum(a * dt) - (forward - forward[0])
    else:
        d = np.cumsum((a - forward * omega) * dt)
    span = float(ta[-1] - ta[0])
    offset = float((d[-1] - d[0]) / span) if span > 0 else float("nan")
    detrended = d - offset * (ta - ta[0])
    q, tau = structure_walk(ta, detrended, 0.0, vrw**2)
    return offset, q, tau


def _accel_moving_std(
    log: SensorLog, gyro_bias: float, s: IdentificationSettings, min_samples: int = 50
) -> float:
    """Std [m/s²] of the lateral residual a_y − v·ω about its median over the samples where the
    robot moves (module doc); NaN without a gyro or with fewer than ``min_samples`` of them."""
    if not log.has("gyro"):
        return float("nan")
    acc, enc, gyro = log.streams["accelerometer"], log.streams["encoders"], log.streams["gyro"]
    ta = np.asarray(acc.t, dtype=float)
    v = np.asarray(enc.values[0], dtype=float)
    ok_e = np.all(np.isfinite(v), axis=1)
    rate = np.asarray(gyro.values[0, :, 0], dtype=float)
    ok_g = np.isfinite(rate)
    if np.count_nonzero(ok_e) < 2 or np.count_nonzero(ok_g) < 2:
        return float("nan")
    inside = (ta >= max(enc.t[ok_e][0], gyro.t[ok_g][0])) & (
        ta <= min(enc.t[ok_e][-1], gyro.t[ok_g][-1])
    )
    forward, omega = _odometry_at(log, ta, gyro_bias)
    residual = np.asarray(acc.values[0, :, 1], dtype=float) - forward * omega
    use = inside & np.isfinite(residual) & (np.abs(forward) >= s.stationary_speed_m_per_s)
    if np.count_nonzero(use) < min_samples:
        return float("nan")
    r = residual[use]
    return float(np.sqrt(np.mean((r - np.median(r)) ** 2)))


def _compass_vs_gyro(
    log: SensorLog, gyro_bias: float, gyro_n: float, s: IdentificationSettings
) -> tuple[float, HeadingDisagreement, float, float]:
    """(σ_c [rad], the structure function's terms, offset [rad], spread [rad]) of
    compass − ∫ gyro."""
    compass, gyro = log.streams["compass"], log.streams["gyro"]
    tg = np.asarray(gyro.t, dtype=float)
    rate = np.nan_to_num(np.asarray(gyro.values[0, :, 0], dtype=float) - gyro_bias)
    # interval readings: the sample at t covers (t_prev, t]; integrate as a step function
    dt = np.diff(tg, prepend=tg[0] - _period(tg))
    heading_g = float(log.initial_pose[2]) + np.cumsum(rate * dt)
    tc = np.asarray(compass.t, dtype=float)
    raw = np.asarray(compass.values[0, :, 0], dtype=float)
    keep = np.isfinite(raw) & (tc >= tg[0]) & (tc <= tg[-1])
    tc, raw = tc[keep], raw[keep]
    if tc.size < 5:
        return float("nan"), HeadingDisagreement.none(), 0.0, s.compass_bias_std_min_rad
    d = np.unwrap(raw - np.interp(tc, tg, heading_g))
    period = _period(tc)
    dd = np.diff(d)
    robust_var = (MAD_TO_STD * np.median(np.abs(dd - np.median(dd)))) ** 2
    n2 = gyro_n**2 if np.isfinite(gyro_n) else 0.0
    sigma_c = float(np.sqrt(max((robust_var - n2 * period) / 2.0, 0.0)))
    early = tc <= tc[0] + s.compass_bias_window_s
    offset = float(np.median(d[early]))
    spread = float(MAD_TO_STD * np.median(np.abs(d - np.median(d))))
    return sigma_c, heading_disagreement_terms(tc, d, sigma_c**2, n2), offset, spread
