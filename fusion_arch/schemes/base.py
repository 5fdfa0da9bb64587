"""Scheme: one Kalman-filter integration architecture (or a baseline) turning a SensorLog into an Estimate.

Taxonomy (Sasiadek & Hartana 2000; Maybeck 1979 §6.8; Nasir & Roth 2012 §4):

* **direct** schemes filter the *total* state (pose, velocities); the filter is the navigation
  loop, so it must iterate fast enough to follow the robot's dynamics;
* **indirect** schemes filter the *errors* of navigation equations that run outside the filter at
  sensor rate; the filter only sees sensor *differences*, whose dynamics are slow, which is why
  they are claimed to tolerate low filter rates. *Feedback*: the estimated errors correct the
  navigation and the sensor parameters, and the error state is reset. *Feed-forward*: the
  estimated errors are only added to the output; the navigation drifts, and its linearisation
  with it.

Every scheme shares the sensor correction form, the navigation equations (``fusion_arch.nav``),
the filter kernels (``fusion_arch.filters``, chosen by ``filter.backend``) and the compass gate
(``fusion_arch.gating``); a comparison therefore isolates the architecture.

A scheme is built from its YAML (``conf/scheme/<name>.yaml``: ``_target_`` plus scheme options)
and the shared parts injected by the runner: :class:`FilterSettings`, the :class:`CompassGate`,
and the :class:`~fusion_arch.sensors.base.SensorSuite` of the sensor grade, whose configured
distributions give the parameter priors and noise levels. It never reads truth: :meth:`run`
strips it from the log before the scheme sees it.
"""

from __future__ import annotations

import abc
import time
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from fusion_arch.errors import SchemeInputError
from fusion_arch.estimate import Estimate
from fusion_arch.filters import make_backend
from fusion_arch.filters.base import KalmanBackend
from fusion_arch.gating import CompassGate, GatingError
from fusion_arch.log import SensorLog
from fusion_arch.sensors.base import SensorSuite


class SchemeError(SchemeInputError):
    """The scheme cannot run on this log or with these settings. The message is one line."""


@dataclass(frozen=True)
class FilterSettings:
    """The filter's iteration rate [Hz], its kernel backend and the update form."""

    rate_hz: float
    backend: KalmanBackend
    sequential_update: bool = True

    @classmethod
    def from_config(
        cls, rate_hz: float, backend: str = "numpy", sequential_update: bool = True
    ) -> FilterSettings:
        rate = float(rate_hz)
        if not (np.isfinite(rate) and rate > 0):
            raise SchemeError(f"filter.rate_hz must be a positive number of hertz, got {rate_hz!r}")
        return cls(
            rate_hz=rate,
            backend=make_backend(str(backend)),
            sequential_update=bool(sequential_update),
        )


class Scheme(abc.ABC):
    """Base class of all schemes. Subclasses implement :meth:`_estimate`."""

    #: streams without which the scheme cannot run at all
    required_streams: ClassVar[tuple[str, ...]] = ()
    #: streams the scheme uses when present (their absence degrades it)
    optional_streams: ClassVar[tuple[str, ...]] = ()
    #: whether ``filter.rate_hz`` means anything to the scheme
    uses_filter: ClassVar[bool] = True

    def __init__(
        self,
        name: str,
        filter_settings: FilterSettings,
        gating: CompassGate,
        sensors: SensorSuite,
    ) -> None:
        self.name = name
        self.filter_settings = filter_settings
        self.gating = gating
        self.sensors = sensors

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, rate_hz={self.filter_settings.rate_hz})"

    def check_log(self, log: SensorLog) -> None:
        """Fail before any work, with one line, if the log lacks what the scheme needs."""
        missing = [s for s in self.required_streams if not log.has(s)]
        if missing:
            raise SchemeError(
                f"scheme {self.name!r} needs the stream(s) {', '.join(missing)}, which this log lacks"
                f" (it has {', '.join(sorted(log.streams)) or 'none'})"
            )
        sensor_rates = [
            float(log.streams[s].attrs.get("rate_hz", np.inf))
            for s in ("encoders", "gyro")
            if log.has(s)
        ]
        if (
            self.uses_filter
            and sensor_rates
            and self.filter_settings.rate_hz > max(sensor_rates) * (1 + 1e-9)
        ):
            raise SchemeError(
                f"filter.rate_hz={self.filter_settings.rate_hz:g} exceeds the sensor rate"
                f" {max(sensor_rates):g} Hz; allowed: 1 Hz up to the sensor rate"
            )
        if log.has("compass") and any(
            s in self.required_streams + self.optional_streams for s in ("compass",)
        ):
            try:
                self.gating.check_log(log)
            except GatingError as exc:
                raise SchemeError(str(exc)) from exc

    def run(self, log: SensorLog) -> Estimate:
        """Estimate the K runs of a log; truth, if present, is removed first."""
        self.check_log(log)
        started = time.perf_counter()
        estimate = self._estimate(log.without_truth())
        timing = dict(estimate.timing)
        timing["total"] = time.perf_counter() - started
        return Estimate(**{**estimate.__dict__, "timing": timing})

    @abc.abstractmethod
    def _estimate(self, log: SensorLog) -> Estimate:
        """The scheme proper."""
