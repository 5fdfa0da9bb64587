"""Fault injection: a SensorLog → SensorLog step after the simulation, before plausibility.

Each fault hits one stream in every run over a time window [``start_s``, ``start_s`` +
``duration_s``] (seconds of log time, from the log's start):

* ``stuck``: every sample in the window repeats the stream's last sample before the window
  (the reading freezes; a sensor whose bus or ADC hangs), or, with ``value``, reads that constant
  in every column (a module that hangs at a stale or default value);
* ``spike``: every sample in the window gets ``magnitude`` added to each column (a glitch; a
  window shorter than one sample period hits the one sample nearest ``start_s``).

A dropped sample (NaN) stays dropped. The faults of a job are ``conf/faults/*.yaml``
(``faults=none`` by default); the study ``fault_study`` sweeps them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.errors import ConfigError
from fusion_arch.log import STREAM_COLUMNS, SensorLog, Stream

__all__ = ["FAULT_KINDS", "Fault", "FaultInjection"]

FAULT_KINDS = ("stuck", "spike")


@dataclass(frozen=True)
class Fault:
    """One fault event on one stream (module doc)."""

    stream: str
    kind: str
    start_s: float
    duration_s: float = 0.0
    magnitude: float = 0.0
    value: float | None = None

    @classmethod
    def from_config(cls, index: int, spec: Mapping[str, Any]) -> Fault:
        owner = f"faults.events[{index}]"
        if not isinstance(spec, Mapping):
            raise ConfigError(f"{owner} must be a mapping with stream, kind, start_s, got {spec!r}")
        keys = {"stream", "kind", "start_s", "duration_s", "magnitude", "value"}
        unknown = sorted(set(spec) - keys)
        if unknown:
            raise ConfigError(
                f"{owner}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(sorted(keys))}"
            )
        stream, kind = spec.get("stream"), spec.get("kind")
        if stream not in STREAM_COLUMNS:
            raise ConfigError(
                f"{owner}.stream={stream!r} is not a stream; allowed: {', '.join(STREAM_COLUMNS)}"
            )
        if kind not in FAULT_KINDS:
            raise ConfigError(f"{owner}.kind={kind!r}; allowed: {', '.join(FAULT_KINDS)}")
        numbers = {}
        for key, default in (("start_s", None), ("duration_s", 0.0), ("magnitude", 0.0)):
            value = spec.get(key, default)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ConfigError(f"{owner}.{key} must be a number, got {value!r}")
            if not math.isfinite(value) or (key != "magnitude" and value < 0):
                raise ConfigError(f"{owner}.{key} must be a finite number >= 0, got {value!r}")
            numbers[key] = float(value)
        if kind == "spike" and numbers["magnitude"] == 0:
            raise ConfigError(f"{owner}: a spike needs a non-zero magnitude")
        value = spec.get("value")
        if value is not None and (
            kind != "stuck"
            or isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            raise ConfigError(
                f"{owner}.value: a finite number, and only for kind=stuck; got {value!r}"
            )
        return cls(
            stream=str(stream),
            kind=str(kind),
            value=None if value is None else float(value),
            **numbers,
        )

    def window(self, stream: Stream, log_start: float) -> np.ndarray:
        """Sample indices of ``stream`` inside the fault window."""
        t0 = log_start + self.start_s
        inside = np.flatnonzero((stream.t >= t0) & (stream.t <= t0 + self.duration_s))
        if inside.size == 0 and self.kind == "spike" and stream.t.size:
            nearest = int(np.argmin(np.abs(stream.t - t0)))
            if stream.t[nearest] >= log_start:
                inside = np.array([nearest])
        return inside

    def apply(self, stream: Stream, log_start: float) -> Stream:
        index = self.window(stream, log_start)
        if index.size == 0:
            return stream
        values = stream.values.copy()
        if self.kind == "spike":
            values[:, index] += self.magnitude
            if self.stream == "compass":  # a heading stays wrapped to (−π, π]
                values[:, index] = wrap_angle(values[:, index])
        else:
            lost = ~np.all(np.isfinite(stream.values[:, index]), axis=-1)[..., None]
            if self.value is not None:
                held = np.full((values.shape[0], 1, values.shape[2]), self.value)
            elif index[0] > 0:
                held = values[:, index[0] - 1 : index[0]]
            else:
                return stream
            values[:, index] = np.where(lost, np.nan, held)
        return replace(stream, values=values)


class FaultInjection:
    """The faults of one job, applied in order."""

    def __init__(self, name: str = "none", events: Sequence[Mapping[str, Any]] | None = None):
        if not isinstance(name, str) or not name:
            raise ConfigError(f"faults.name must be a non-empty string, got {name!r}")
        self.name = name
        self.events = tuple(
            e if isinstance(e, Fault) else Fault.from_config(i, e)
            for i, e in enumerate(events or ())
        )

    def __repr__(self) -> str:
        return f"FaultInjection(name={self.name!r}, events={len(self.events)})"

    def apply(self, log: SensorLog) -> SensorLog:
        if not self.events:
            return log
        streams = dict(log.streams)
        start = log.start_time
        for fault in self.events:
            if fault.stream in streams:
                streams[fault.stream] = fault.apply(streams[fault.stream], start)
        return replace(log, streams=streams)
