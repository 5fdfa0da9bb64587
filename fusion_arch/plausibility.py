"""Sensor plausibility: a SensorLog → SensorLog step that removes readings no robot can produce.

The runner applies it after the simulation (or the loading of a recorded log) and any injected
faults, before the scheme, like the input checks of a robot's driver layer. A removed reading
becomes NaN in its run, exactly as a dropout, so every scheme handles it without change. Limits
are configured per stream name (``conf/plausibility/*.yaml``), each optional:

* **range**: ``min`` ≤ value ≤ ``max`` for every column (for ``compass`` the heading is wrapped,
  so only its finiteness is checked);
* **rate of change**: |x_k − x_j| ≤ ``max_rate_per_s`` · (t_k − t_j) + ``step_margin``, with j
  the run's last *accepted* sample (so one spike removes one sample, not its neighbour, and a
  long gap allows a larger change); the compass difference is wrapped to (−π, π];
* **stuck-at**: a reading bit-identical to its predecessor for more than ``stuck_s`` seconds is
  removed from there on — applied only to streams whose log declares white measurement noise
  (``Stream.attrs["measurement_noise_std"]`` all > 0), whose readings cannot repeat by chance;
  the ``ideal`` grade and noise-free streams are never checked.

Counts of the removed readings per run and stream go into the results table as
``implausible_<stream>`` (:data:`fusion_arch.metrics.registry.PLAUSIBILITY_METRICS`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from fusion_arch.errors import ConfigError
from fusion_arch.log import STREAM_COLUMNS, SensorLog, Stream

__all__ = ["PlausibilityCheck", "StreamLimits"]


def _optional_number(owner: str, key: str, value: Any, positive: bool = False) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{owner}.{key} must be a finite number or null, got {value!r}")
    if positive and value <= 0:
        raise ConfigError(f"{owner}.{key} must be positive or null, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class StreamLimits:
    """Limits of one stream (see the module doc); ``None`` disables a check."""

    min: float | None = None
    max: float | None = None
    max_rate_per_s: float | None = None
    step_margin: float = 0.0
    stuck_s: float | None = None

    @classmethod
    def from_config(cls, stream: str, spec: Mapping[str, Any] | None) -> StreamLimits:
        owner = f"plausibility.limits.{stream}"
        spec = dict(spec or {})
        unknown = sorted(set(spec) - {"min", "max", "max_rate_per_s", "step_margin", "stuck_s"})
        if unknown:
            raise ConfigError(
                f"{owner}: unknown key(s) {', '.join(unknown)}; allowed: min, max,"
                " max_rate_per_s, step_margin, stuck_s"
            )
        low = _optional_number(owner, "min", spec.get("min"))
        high = _optional_number(owner, "max", spec.get("max"))
        if low is not None and high is not None and low >= high:
            raise ConfigError(f"{owner}: min must be below max, got min={low:g}, max={high:g}")
        margin = _optional_number(owner, "step_margin", spec.get("step_margin", 0.0))
        if margin is None or margin < 0:
            raise ConfigError(
                f"{owner}.step_margin must be a number >= 0, got {spec.get('step_margin')!r}"
            )
        return cls(
            min=low,
            max=high,
            max_rate_per_s=_optional_number(
                owner, "max_rate_per_s", spec.get("max_rate_per_s"), True
            ),
            step_margin=margin,
            stuck_s=_optional_number(owner, "stuck_s", spec.get("stuck_s"), True),
        )


@dataclass(frozen=True)
class PlausibilityCheck:
    """Range, rate-of-change and stuck-at checks keyed by stream name (module doc)."""

    name: str = "none"
    limits: Mapping[str, StreamLimits] = field(default_factory=dict)

    def __init__(self, name: str = "none", limits: Mapping[str, Any] | None = None) -> None:
        if not isinstance(name, str) or not name:
            raise ConfigError(f"plausibility.name must be a non-empty string, got {name!r}")
        parsed: dict[str, StreamLimits] = {}
        for stream, spec in dict(limits or {}).items():
            if stream not in STREAM_COLUMNS:
                raise ConfigError(
                    f"plausibility.limits.{stream}: unknown stream; allowed: "
                    + ", ".join(STREAM_COLUMNS)
                )
            parsed[stream] = (
                spec if isinstance(spec, StreamLimits) else StreamLimits.from_config(stream, spec)
            )
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "limits", parsed)

    def apply(self, log: SensorLog) -> tuple[SensorLog, dict[str, np.ndarray]]:
        """The log with implausible readings set to NaN, and per stream the (K,) counts removed."""
        streams = dict(log.streams)
        counts: dict[str, np.ndarray] = {}
        for name in STREAM_COLUMNS:
            limits = self.limits.get(name)
            if name not in streams or limits is None:
                counts[name] = np.zeros(log.runs, dtype=np.int64)
                continue
            stream = streams[name]
            reject = implausible(stream, limits, wrapped=name == "compass")
            counts[name] = reject.sum(axis=1).astype(np.int64)
            if reject.any():
                values = stream.values.copy()
                values[reject] = np.nan
                streams[name] = replace(stream, values=values)
        return replace(log, streams=streams), counts


def implausible(stream: Stream, limits: StreamLimits, wrapped: bool = False) -> np.ndarray:
    """(K, N) True where a sample that exists fails the range, rate or stuck check."""
    values = np.asarray(stream.values, dtype=np.float64)
    present = np.all(np.isfinite(values), axis=-1)
    reject = np.zeros(present.shape, dtype=bool)
    if not wrapped:
        if limits.min is not None:
            reject |= np.any(values < limits.min, axis=-1)
        if limits.max is not None:
            reject |= np.any(values > limits.max, axis=-1)
    reject &= present
    if limits.max_rate_per_s is not None:
        reject |= _rate_violations(stream.t, values, present & ~reject, limits, wrapped)
    if limits.stuck_s is not None and _declares_noise(stream):
        reject |= _stuck(stream.t, values, present & ~reject, limits.stuck_s)
    return reject


def _declares_noise(stream: Stream) -> bool:
    noise = stream.attrs.get("measurement_noise_std")
    if noise is None:
        return False
    noise = np.atleast_1d(np.asarray(noise, dtype=np.float64))
    return bool(noise.size and np.all(noise > 0))


def _forward_filled(
    t: np.ndarray, values: np.ndarray, candidate: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per run and sample: the value and time of the run's last candidate sample before it."""
    runs, samples = candidate.shape
    index = np.where(candidate, np.arange(samples)[None], -1)
    last = np.maximum.accumulate(index, axis=1)
    previous = np.concatenate([np.full((runs, 1), -1), last[:, :-1]], axis=1)
    safe = np.clip(previous, 0, None)
    value = np.take_along_axis(values, safe[..., None], axis=1)
    value[previous < 0] = np.nan
    time = np.where(previous >= 0, t[safe], np.nan)
    return value, time


def _rate_violations(
    t: np.ndarray, values: np.ndarray, candidate: np.ndarray, limits: StreamLimits, wrapped: bool
) -> np.ndarray:
    """Compare each sample with the run's last *accepted* one (sequential over samples,
    vectorised over runs). Until the first sample that breaks the limit against its predecessor
    every sample is accepted, so the sequential pass starts there (clean logs never need it)."""
    rate, margin = float(limits.max_rate_per_s or 0.0), limits.step_margin

    def breaks(value: np.ndarray, last_value: np.ndarray, last_t: np.ndarray, now: np.ndarray):
        change = value - last_value
        if wrapped:
            change = np.angle(np.exp(1j * change))
        with np.errstate(invalid="ignore"):
            return np.any(np.abs(change) > (rate * (now - last_t))[..., None] + margin, axis=-1)

    previous_value, previous_t = _forward_filled(t, values, candidate)
    suspect = candidate & breaks(
        values, previous_value, previous_t, np.broadcast_to(t, candidate.shape)
    )
    reject = np.zeros_like(candidate)
    if not suspect.any():
        return reject
    first = int(np.flatnonzero(suspect.any(axis=0))[0])
    last_value, last_t = previous_value[:, first].copy(), previous_t[:, first].copy()
    for k in range(first, candidate.shape[1]):
        here = candidate[:, k]
        if not here.any():
            continue
        bad = here & breaks(values[:, k], last_value, last_t, np.full(here.shape, t[k]))
        accept = here & ~bad
        reject[:, k] = bad
        last_value[accept] = values[accept, k]
        last_t[accept] = t[k]
    return reject


def _stuck(t: np.ndarray, values: np.ndarray, candidate: np.ndarray, stuck_s: float) -> np.ndarray:
    """Readings equal to the run's previous present reading for longer than ``stuck_s``: per run,
    the time since the first sample of the current streak of identical readings."""
    reject = np.zeros_like(candidate)
    for r in range(candidate.shape[0]):
        index = np.flatnonzero(candidate[r])
        if index.size < 2:
            continue
        v = values[r, index]
        changed = np.concatenate([[True], np.any(v[1:] != v[:-1], axis=-1)])
        start = np.maximum.accumulate(np.where(changed, np.arange(index.size), 0))
        times = t[index]
        reject[r, index] = ~changed & (times - times[start] > stuck_s)
    return reject
