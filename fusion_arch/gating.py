"""Compass acceptance (gating): which electronic-compass readings may correct the heading.

Nasir & Roth (2012, §5) accept a compass reading only while the tri-axial magnetometer sees the
field strength measured at the start point: with ‖B_start‖ the start value,

    field-strength test:  | ‖B(t)‖ − ‖B_start‖ | ≤ ε_F · ‖B_start‖            (ε_F relative)

Further criteria, all optional and combined by logical AND:

    inclination test:     | I(t) − I_start | ≤ ε_I,   I = atan2(−B_z, √(B_x² + B_y²))
                          (a planar robot: body z is world z, so the dip angle is measurable;
                          ferromagnetic disturbances change it as well as ‖B‖ — Afzal et al.,
                          "Assessment of indoor magnetic field anomalies", Sensors 2011)
    χ² innovation gate:   ν² / S ≤ χ²₁(p)   (Bar-Shalom, Li & Kirubarajan 2001 §5.4), applied by
                          the scheme inside its update, where ν and S are known
    minimum healthy time: after a failed magnetometer test, readings are accepted again only once
                          the tests have passed continuously for ``min_healthy_s``.
    stuck-value test:     the compass computes its heading ψ_c from the same horizontal field
                          the magnetometer measures, ψ_m = −atan2(B_y, B_x), so ψ_c − ψ_m stays
                          near a per-run offset Δ (declination, mounting, compass bias; the median
                          over the start window) wherever the field is disturbed. A reading is
                          rejected (a) while the compass repeats one value bit for bit and ψ_m has
                          turned by more than ε_S since that value first appeared (a hung compass
                          while the robot turns), or (b) when |wrap(ψ_c − ψ_m − Δ)| exceeds
                          :data:`COMPASS_FIELD_DISAGREEMENT_DEG` (a compass stuck at, or jumped to,
                          a wrong value). The field-strength test, seeing a healthy field, can
                          tell neither. (b) is loose because the magnetometer's residual hard iron
                          (1 µT on a 20 µT horizontal field for mems_2012) turns ψ_m by up to ~20°
                          against ψ_c as the robot turns; a repeated value of a noisy compass
                          while the field turns by ε_S = 10° does not happen by chance.

Accepted readings still carry the disturbances the tests cannot see (a few tenths of a degree
from distant iron, more near a source the field-strength test misses). The gate states their
size, ``residual_heading_std_deg``; schemes add its square to the compass noise variance. Without
it, a perfect (``ideal``) compass in a disturbed building would be trusted to the last digit.

A log without a magnetometer (many robots publish an AHRS heading but no magnetic field) cannot
run the magnetometer tests; a gate with ``without_magnetometer_chi2_probability`` set (the shipped
``field_strength`` and ``combined`` gates: 0.99) then tests each reading's innovation against χ²
at that probability instead (:meth:`CompassGate.for_log`), a gate without it refuses the log.

``B_start`` and ``I_start`` are per-run means over the magnetometer samples of the first
``start_window_s`` seconds (the robot stands still at the start point). A compass sample takes the
magnetometer sample nearest in time; with none within 1.5 magnetometer periods, or a dropped one,
the magnetometer tests fail for that sample (nothing confirms the field is clean).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np

from fusion_arch.errors import ConfigError
from fusion_arch.jit import contiguous
from fusion_arch.log import SensorLog

#: [deg] (b) of the stuck-value test: the compass–field disagreement no healthy compass reaches.
COMPASS_FIELD_DISAGREEMENT_DEG = 45.0


class GatingError(ConfigError):
    """The gate cannot run on this log (e.g. a magnetometer test without a magnetometer)."""


@dataclass(frozen=True)
class CompassGate:
    """Acceptance criteria for compass readings; ``None`` disables a criterion."""

    name: str = "none"
    field_strength_tolerance: float | None = None
    inclination_tolerance_deg: float | None = None
    chi2_probability: float | None = None
    min_healthy_s: float = 0.0
    start_window_s: float = 1.0
    residual_heading_std_deg: float = 0.5
    stuck_compass_tolerance_deg: float | None = None
    #: on a log without a magnetometer the magnetometer tests cannot run: with a probability
    #: here they give way to the innovation χ² test at it (as ``gating=chi2``; a user's bag
    #: often has an AHRS heading but no magnetic-field topic); None: such a log is refused
    without_magnetometer_chi2_probability: float | None = None

    def __post_init__(self) -> None:
        if self.field_strength_tolerance is not None and not self.field_strength_tolerance > 0:
            raise ValueError(
                f"gating.field_strength_tolerance must be a positive fraction of the start field strength"
                f" or null, got {self.field_strength_tolerance}"
            )
        if self.inclination_tolerance_deg is not None and not self.inclination_tolerance_deg > 0:
            raise ValueError(
                f"gating.inclination_tolerance_deg must be positive degrees or null, got {self.inclination_tolerance_deg}"
            )
        if self.chi2_probability is not None and not 0 < self.chi2_probability < 1:
            raise ValueError(
                f"gating.chi2_probability must lie in (0, 1) or be null, got {self.chi2_probability}"
            )
        if not self.residual_heading_std_deg >= 0:
            raise ValueError(
                f"gating.residual_heading_std_deg must be >= 0 degrees, got {self.residual_heading_std_deg}"
            )
        if self.stuck_compass_tolerance_deg is not None and not (
            0 < self.stuck_compass_tolerance_deg < 180
        ):
            raise ValueError(
                "gating.stuck_compass_tolerance_deg must lie in (0, 180) degrees or be null, got"
                f" {self.stuck_compass_tolerance_deg}"
            )
        if self.min_healthy_s < 0 or self.start_window_s <= 0:
            raise ValueError("gating.min_healthy_s must be >= 0 s and gating.start_window_s > 0 s")

    @property
    def residual_heading_variance(self) -> float:
        """[rad²] variance of the disturbance left in accepted compass readings."""
        return float(np.radians(self.residual_heading_std_deg)) ** 2

    @property
    def uses_magnetometer(self) -> bool:
        return (
            self.field_strength_tolerance is not None
            or self.inclination_tolerance_deg is not None
            or self.stuck_compass_tolerance_deg is not None
        )

    def for_log(self, log: SensorLog) -> CompassGate:
        """The gate that runs on ``log``: itself, or — magnetometer tests, no magnetometer, and
        a fallback probability — its χ² fallback (module doc)."""
        fallback = self.without_magnetometer_chi2_probability
        if not self.uses_magnetometer or log.has("magnetometer") or fallback is None:
            return self
        return replace(
            self,
            field_strength_tolerance=None,
            inclination_tolerance_deg=None,
            stuck_compass_tolerance_deg=None,
            chi2_probability=self.chi2_probability or fallback,
            min_healthy_s=0.0,
        )

    def check_log(self, log: SensorLog) -> None:
        """Fail before any work if the gate needs a stream the log lacks."""
        if self.for_log(log).uses_magnetometer and not log.has("magnetometer"):
            raise GatingError(
                f"gating {self.name!r} needs a magnetometer stream and this log has none;"
                " use gating=none or gating=chi2"
            )

    def magnetometer_decisions(self, log: SensorLog) -> tuple[np.ndarray, np.ndarray]:
        """Compass times (C,) and the magnetometer-based acceptance (K, C) incl. minimum healthy time."""
        if not log.has("compass"):
            return np.zeros(0), np.zeros((log.runs, 0), dtype=bool)
        compass = log.streams["compass"]
        ok = np.broadcast_to(compass.valid, compass.valid.shape).copy()
        if not self.for_log(log).uses_magnetometer:  # none needed, or its χ² fallback
            return compass.t, ok
        self.check_log(log)
        mag = log.streams["magnetometer"]
        field = _nearest_samples(
            mag.t, mag.values, compass.t, 1.5 / float(mag.attrs.get("rate_hz", _rate(mag.t)))
        )
        start = mag.t <= mag.t[0] + self.start_window_s
        strength = np.linalg.norm(field, axis=-1)
        with np.errstate(invalid="ignore"):
            start_strength = np.nanmean(np.linalg.norm(mag.values[:, start], axis=-1), axis=1)
            healthy = np.isfinite(strength)
            if self.field_strength_tolerance is not None:
                deviation = np.abs(strength - start_strength[:, None])
                healthy &= deviation <= self.field_strength_tolerance * start_strength[:, None]
            if self.inclination_tolerance_deg is not None:
                incl = _inclination(field)
                start_incl = np.nanmean(_inclination(mag.values[:, start]), axis=1)
                healthy &= (
                    np.abs(np.degrees(incl - start_incl[:, None])) <= self.inclination_tolerance_deg
                )
            if self.stuck_compass_tolerance_deg is not None:
                healthy &= self.compass_follows_field(compass.t, compass.values[..., 0], field)
        healthy &= ok
        return compass.t, _apply_min_healthy(compass.t, healthy, self.min_healthy_s)

    def compass_follows_field(
        self, t: np.ndarray, heading: np.ndarray, field: np.ndarray
    ) -> np.ndarray:
        """(K, C) the stuck-value test of the module doc (False where either reading is missing)."""
        tolerance = np.radians(float(self.stuck_compass_tolerance_deg or 0.0))
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # runs without any reading: NaN
            field_heading = -np.arctan2(field[..., 1], field[..., 0])
            difference = np.angle(np.exp(1j * (heading - field_heading)))
            start = t <= t[0] + self.start_window_s if t.size else np.zeros(0, dtype=bool)
            reference = np.where(start[None], difference, np.nan)
            if not start.any() or np.all(np.isnan(reference)):
                reference = difference
            # circular median: the median of the differences around their circular mean
            mean = np.angle(np.nanmean(np.exp(1j * reference), axis=1))
            offset = mean + np.nanmedian(np.angle(np.exp(1j * (reference - mean[:, None]))), axis=1)
            error = np.angle(np.exp(1j * (difference - offset[:, None])))
            agrees = np.abs(error) <= np.radians(COMPASS_FIELD_DISAGREEMENT_DEG)
        return agrees & ~_repeated_while_turning(heading, field_heading, tolerance)


def _repeated_while_turning(
    heading: np.ndarray, field_heading: np.ndarray, tolerance: float, compiled: bool = True
) -> np.ndarray:
    """(K, C) the compass repeats its value while the field heading turned > tolerance.

    A scan over the samples (the field heading unwrapped as it goes, the compass value and the
    field heading when it last changed). ``compiled``: in one numba loop
    (:func:`fusion_arch.filters.compiled.repeated_while_turning`: a Python loop over an hour's
    36,000 compass samples cost ≈ 4 s); else the numpy loop below, its reference (equal,
    ``tests/test_gating.py``)."""
    if compiled:
        from fusion_arch.filters.compiled import repeated_while_turning  # numba: on first use

        return repeated_while_turning(
            contiguous(heading), contiguous(field_heading), float(tolerance)
        )
    runs, samples = heading.shape
    stuck = np.zeros((runs, samples), dtype=bool)
    value = np.full(runs, np.nan)
    field_at_value = np.full(runs, np.nan)
    field_now = np.full(runs, np.nan)  # unwrapped field heading
    for c in range(samples):
        step = np.angle(np.exp(1j * (field_heading[:, c] - np.angle(np.exp(1j * field_now)))))
        field_now = np.where(
            np.isfinite(field_now), field_now + np.nan_to_num(step), field_heading[:, c]
        )
        same = heading[:, c] == value
        new = ~same & np.isfinite(heading[:, c])
        value = np.where(new, heading[:, c], value)
        field_at_value = np.where(new, field_now, field_at_value)
        with np.errstate(invalid="ignore"):
            stuck[:, c] = same & (np.abs(field_now - field_at_value) > tolerance)
    return stuck


def _rate(t: np.ndarray) -> float:
    return (t.size - 1) / (t[-1] - t[0]) if t.size > 1 else 1.0


def _inclination(field: np.ndarray) -> np.ndarray:
    return np.arctan2(-field[..., 2], np.hypot(field[..., 0], field[..., 1]))


def _nearest_samples(
    t: np.ndarray, values: np.ndarray, query: np.ndarray, max_gap: float
) -> np.ndarray:
    """values (K, N, d) at the sample nearest each query time; NaN if farther than ``max_gap``."""
    right = np.clip(np.searchsorted(t, query), 0, t.size - 1)
    left = np.clip(right - 1, 0, t.size - 1)
    nearest = np.where(np.abs(t[left] - query) <= np.abs(t[right] - query), left, right)
    out = values[:, nearest].copy()
    out[:, np.abs(t[nearest] - query) > max_gap] = np.nan
    return out


def _apply_min_healthy(t: np.ndarray, healthy: np.ndarray, min_healthy_s: float) -> np.ndarray:
    """(K, C) healthy samples whose healthy streak has lasted ``min_healthy_s`` [s] (t − t of
    the streak's first sample); a run healthy since its first sample is accepted at once."""
    if min_healthy_s <= 0:
        return healthy
    index = np.arange(t.size)
    last_bad = np.maximum.accumulate(np.where(healthy, -1, index[None, :]), axis=1)
    streak_start = np.minimum(last_bad + 1, t.size - 1)
    since = np.where(last_bad < 0, -np.inf, t[streak_start])
    return healthy & (t[None, :] - since >= min_healthy_s)
