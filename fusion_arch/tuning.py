"""Tuning: what a filter *assumes* about its sensors — noise levels, parameter priors, random walks.

What the simulator draws (``sensors``) and what a filter assumes (``tuning``) are kept apart
(the project's design decision "tuning is not truth"): a scheme is told how good its sensors are
supposed to be, never what their errors are. :func:`matched_tuning` reads a sensor grade's own
noise figures (:meth:`~fusion_arch.sensors.base.SensorModel.noise_spec`) — the matched filter of
a simulation study; :meth:`Tuning.scaled` mis-tunes it on purpose.

Noise floors keep the innovation covariance invertible with the ``ideal`` grade, whose noise is
exactly zero; they are orders of magnitude below any real sensor's figures (mems_modern: encoder
≈ 3 mm/s, gyro ARW ≈ 2e-4 rad/√s, accelerometer ≈ 7e-4 m/s²/√Hz, compass ≈ 0.01 rad). The
accelerometer floor is larger than the others on purpose: the interval-mean models of the direct
filter (a_y = v̄·ω̄) are only exact to first order, and the floor keeps that model error from
overriding the encoders.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from fusion_arch.log import SENSOR_PARAMETERS
from fusion_arch.sensors.base import NoiseSpec, ParameterPrior, SensorSuite

#: Lower bounds of the assumed noise (see the module docstring).
NOISE_FLOORS = {
    "encoder_speed_std": 1e-6,  # m/s per sample
    "gyro_noise_density": 1e-6,  # rad/√s
    "accel_noise_density": 1e-4,  # m/s²/√Hz
    "compass_std": 1e-6,  # rad
}

PARAMETER_NAMES: tuple[str, ...] = tuple(SENSOR_PARAMETERS)


@dataclass(frozen=True)
class Tuning:
    """The noise model and priors a filter assumes.

    * ``noise``: stream name → :class:`~fusion_arch.sensors.base.NoiseSpec`, the noise figures
      assumed for that stream (per-sample std, white part, count length, bias drift);
    * ``priors``: parameter name → :class:`ParameterPrior` (mean, std) for the parameters whose
      sensors the robot has; ``parameter_random_walk``: name → [unit/√s] (bias instabilities);
    * ``parameter_correlation_time_s``: name → T [s] for parameters that are first-order
      Gauss–Markov processes about their prior mean instead of random walks (Maybeck 1979,
      *Stochastic Models, Estimation and Control* vol. 1, §4.11): over a step Δ the estimate
      reverts, b̂ ← μ + (b̂ − μ)·e^(−Δ/T), and its variance follows
      P ← e^(−2Δ/T)·P + q²·T/2·(1 − e^(−2Δ/T)), q the parameter's ``parameter_random_walk``
      (stationary std q·√(T/2)). The slow magnetic deflection of a compass near parked vehicles
      is such a process (issue 9); a constant mounting offset needs no state of its own, for
      against an absolute heading from the compass alone it is unobservable anyway.

    The properties below are the figures the core models read, with the noise floors applied:
    ``encoder_speed_std`` [m/s] one wheel's mean speed per sample (white noise and tick-count
    error), ``encoder_tick_m`` [m] the tick length and ``encoder_white_std`` [m/s] the white part
    alone — tick-count errors telescope (the error of a sum of consecutive interval means is that
    of one count, not of √J); ``gyro_noise_density`` [rad/√s] (angle random walk);
    ``accel_noise_density`` [m/s²/√Hz] (velocity random walk); ``compass_std`` [rad] per reading.
    """

    name: str
    noise: Mapping[str, NoiseSpec] = field(default_factory=dict)
    priors: Mapping[str, ParameterPrior] = field(default_factory=dict)
    parameter_random_walk: Mapping[str, float] = field(default_factory=dict)
    parameter_correlation_time_s: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        unknown = (
            set(self.priors)
            | set(self.parameter_random_walk)
            | set(self.parameter_correlation_time_s)
        ) - set(PARAMETER_NAMES)
        if unknown:
            raise ValueError(
                f"tuning {self.name!r}: unknown parameters {sorted(unknown)};"
                f" allowed: {', '.join(PARAMETER_NAMES)}"
            )
        bad = [
            n
            for n, t in self.parameter_correlation_time_s.items()
            if not (np.isfinite(float(t)) and float(t) > 0)
        ]
        if bad:
            raise ValueError(
                f"tuning {self.name!r}: parameter_correlation_time_s of {bad} must be > 0 s"
            )

    # ------------------------------------------------------------------ noise figures
    def stream_noise(self, stream: str) -> NoiseSpec | None:
        """The assumed noise of ``stream`` (None if the tuning knows no such stream)."""
        return self.noise.get(stream)

    def _figure(self, stream: str, attribute: str, floor: str | None = None) -> float:
        spec = self.noise.get(stream)
        value = float(np.atleast_1d(getattr(spec, attribute))[0]) if spec is not None else 0.0
        return value if floor is None else max(value, NOISE_FLOORS[floor])

    @property
    def encoder_speed_std(self) -> float:
        return self._figure("encoders", "per_sample_std", "encoder_speed_std")

    @property
    def encoder_white_std(self) -> float:
        return self._figure("encoders", "white_std", "encoder_speed_std")

    @property
    def encoder_tick_m(self) -> float:
        return self._figure("encoders", "count_length")

    @property
    def gyro_noise_density(self) -> float:
        return self._figure("gyro", "noise_density", "gyro_noise_density")

    @property
    def accel_noise_density(self) -> float:
        return self._figure("accelerometer", "noise_density", "accel_noise_density")

    @property
    def compass_std(self) -> float:
        return self._figure("compass", "per_sample_std", "compass_std")

    # ------------------------------------------------------------------ parameter vectors
    def prior_mean(self, runs: int) -> np.ndarray:
        """(K, 10) prior means in PARAMETER_NAMES order (0 for parameters without a prior)."""
        mean = np.array([self.priors[n].mean if n in self.priors else 0.0 for n in PARAMETER_NAMES])
        return np.broadcast_to(mean, (runs, mean.size)).copy()

    def prior_std(self) -> np.ndarray:
        """(10,) prior standard deviations (0: the parameter is not estimated)."""
        return np.array([self.priors[n].std if n in self.priors else 0.0 for n in PARAMETER_NAMES])

    def random_walk(self) -> np.ndarray:
        """(10,) random-walk densities [unit/√s] in PARAMETER_NAMES order; 0 for the Gauss–Markov
        parameters (:meth:`gauss_markov` drives those)."""
        return np.array(
            [
                0.0
                if n in self.parameter_correlation_time_s
                else float(self.parameter_random_walk.get(n, 0.0))
                for n in PARAMETER_NAMES
            ]
        )

    def gauss_markov(self) -> dict[str, tuple[float, float]]:
        """Parameter name → (q [unit/√s], T [s]) of the Gauss–Markov parameters."""
        return {
            n: (float(self.parameter_random_walk.get(n, 0.0)), float(t))
            for n, t in self.parameter_correlation_time_s.items()
        }

    def scaled(self, noise_factor: float) -> Tuning:
        """The same tuning with every white-noise level multiplied by ``noise_factor``."""
        f = float(noise_factor)
        if not (np.isfinite(f) and f > 0):
            raise ValueError(f"noise_factor must be a positive number, got {noise_factor!r}")
        noise = {
            stream: replace(
                spec,
                per_sample_std=spec.per_sample_std * f,
                white_std=spec.white_std * f,
                count_length=spec.count_length * f,
            )
            for stream, spec in self.noise.items()
        }
        return replace(self, name=f"{self.name}x{f:g}", noise=noise)


def matched_tuning(sensors: SensorSuite) -> Tuning:
    """The tuning of a sensor grade's own noise figures (floors applied; module docstring)."""
    noise = {stream: model.noise_spec() for stream, model in sensors.sensors.items()}
    walk: dict[str, float] = {}
    for stream, spec in noise.items():
        names = [n for n, s in SENSOR_PARAMETERS.items() if s == stream and n.startswith("b_")]
        for name, value in zip(names, spec.bias_random_walk, strict=False):
            if value > 0:
                walk[name] = float(value)
    return Tuning(
        name=sensors.name,
        noise=noise,
        priors=sensors.parameter_priors(),
        parameter_random_walk=walk,
    )


# ---------------------------------------------------------------------------- the tuning group
#: ``tuning.kind`` of conf/tuning/*.yaml.
TUNING_KINDS: tuple[str, ...] = ("matched", "identified", "file")
TUNING_FORMAT = "fusion_arch.tuning"
TUNING_FORMAT_VERSION = 1
#: Units of the NoiseSpec fields in a tuning file, per stream (written into its header).
STREAM_UNITS = {
    "encoders": "m/s",
    "gyro": "rad/s",
    "accelerometer": "m/s^2",
    "magnetometer": "T",
    "compass": "rad",
}


@dataclass(frozen=True)
class TuningChoice:
    """A ``conf/tuning`` entry: where the filter's assumptions come from.

    * ``matched``: the sensor grade's own figures (:func:`matched_tuning`), every white-noise level
      times ``noise_factor`` (1: exactly the matched tuning; ⅓ and 3: the mis-tuning study);
    * ``identified``: estimated from the recorded log itself (:mod:`fusion_arch.identification`,
      ``identification`` holds its settings), times ``noise_factor``; on a simulation from run
      0's streams without truth or reference (``fusion_arch.experiment``);
    * ``file``: read from a tuning YAML (``path``; written by ``task=identify``), times
      ``noise_factor``.
    """

    kind: str = "matched"
    noise_factor: float = 1.0
    path: str | None = None
    identification: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in TUNING_KINDS:
            raise ValueError(
                f"tuning.kind must be one of {', '.join(TUNING_KINDS)}, got {self.kind!r}"
            )
        f = self.noise_factor
        if isinstance(f, bool) or not isinstance(f, int | float) or not (np.isfinite(f) and f > 0):
            raise ValueError(f"tuning.noise_factor must be a positive number, got {f!r}")
        if self.kind == "file" and not self.path:
            raise ValueError(
                "tuning=file needs tuning.path=<a tuning YAML written by task=identify>"
            )
        if self.identification is not None and not isinstance(self.identification, Mapping):
            raise ValueError("tuning.identification must be a mapping of settings")

    @property
    def label(self) -> str:
        """The results' ``tuning`` key: ``matched``, ``identified``, ``file:<name>``, with ``x<f>``
        for a noise factor other than 1 (``matchedx0.333333``, ``matchedx3``)."""
        base = f"file:{Path(str(self.path)).stem}" if self.kind == "file" else self.kind
        return base if self.noise_factor == 1.0 else f"{base}x{self.noise_factor:g}"

    @property
    def needs_log(self) -> bool:
        return self.kind == "identified"

    def settings(self) -> Any:
        from fusion_arch.identification import IdentificationSettings

        return IdentificationSettings.from_mapping(self.identification)

    def resolve(self, sensors: SensorSuite, log: Any = None) -> Tuning:
        """The Tuning this choice stands for (``log``: the recorded log, for ``identified``)."""
        if self.kind == "matched":
            tuning = matched_tuning(sensors)
        elif self.kind == "file":
            tuning = load_tuning(Path(str(self.path)).expanduser())
        else:
            if log is None:
                raise ValueError(
                    "tuning=identified estimates the noise from a recorded log and needs one;"
                    " allowed: dataset=<a conf/dataset entry>, or tuning=matched for a simulation"
                )
            from fusion_arch.identification import identify_tuning

            tuning = identify_tuning(log, self.settings()).tuning
        return tuning if self.noise_factor == 1.0 else tuning.scaled(self.noise_factor)


def _spec_document(spec: NoiseSpec) -> dict[str, Any]:
    return {
        "sample_period_s": float(spec.sample_period_s),
        "per_sample_std": [float(x) for x in np.atleast_1d(spec.per_sample_std)],
        "white_std": [float(x) for x in np.atleast_1d(spec.white_std)],
        "bias_random_walk": [float(x) for x in np.atleast_1d(spec.bias_random_walk)],
        "count_length": float(spec.count_length),
        "bias_correlation_time_s": (
            None if spec.bias_correlation_time_s is None else float(spec.bias_correlation_time_s)
        ),
    }


def tuning_document(tuning: Tuning, provenance: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """A plain mapping of ``tuning`` (what :func:`save_tuning` writes, :func:`tuning_from_document`
    reads); ``provenance`` is kept under ``identification`` and ignored when read back."""
    document: dict[str, Any] = {
        "format": TUNING_FORMAT,
        "version": TUNING_FORMAT_VERSION,
        "name": tuning.name,
        "noise": {stream: _spec_document(spec) for stream, spec in tuning.noise.items()},
        "priors": {
            name: {"mean": float(p.mean), "std": float(p.std)} for name, p in tuning.priors.items()
        },
        "parameter_random_walk": {k: float(v) for k, v in tuning.parameter_random_walk.items()},
        "parameter_correlation_time_s": {
            k: float(v) for k, v in tuning.parameter_correlation_time_s.items()
        },
    }
    if provenance:
        document["identification"] = dict(provenance)
    return document


_SPEC_KEYS = {f for f in NoiseSpec.__dataclass_fields__}


def tuning_from_document(document: Any, source: str = "tuning") -> Tuning:
    """The Tuning of a mapping written by :func:`tuning_document`; ValueError names the bad key."""
    if not isinstance(document, Mapping) or document.get("format") != TUNING_FORMAT:
        raise ValueError(f"{source}: not a fusion_arch tuning file (format: {TUNING_FORMAT})")
    if document.get("version") != TUNING_FORMAT_VERSION:
        raise ValueError(
            f"{source}: tuning file version {document.get('version')!r}; this version reads"
            f" {TUNING_FORMAT_VERSION}"
        )
    noise: dict[str, NoiseSpec] = {}
    for stream, spec in (document.get("noise") or {}).items():
        if not isinstance(spec, Mapping):
            raise ValueError(f"{source}: noise.{stream} must be a mapping")
        unknown = sorted(set(spec) - _SPEC_KEYS)
        missing = sorted({"sample_period_s", "per_sample_std"} - set(spec))
        if unknown or missing:
            raise ValueError(
                f"{source}: noise.{stream}: unknown keys {unknown}, missing keys {missing};"
                f" allowed: {', '.join(sorted(_SPEC_KEYS))}"
            )
        try:
            per_sample = np.asarray(spec["per_sample_std"], dtype=float)
            white = np.asarray(spec.get("white_std", per_sample), dtype=float)
            walk = np.asarray(spec.get("bias_random_walk", np.zeros_like(per_sample)), dtype=float)
            period = float(spec["sample_period_s"])
            count = float(spec.get("count_length", 0.0))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{source}: noise.{stream}: numbers expected ({exc})") from exc
        values = np.concatenate([per_sample.ravel(), white.ravel(), walk.ravel(), [count]])
        if not (np.all(np.isfinite(values)) and np.all(values >= 0)) or not period > 0:
            raise ValueError(
                f"{source}: noise.{stream}: noise figures must be finite and ≥ 0 and"
                " sample_period_s > 0"
            )
        correlation = spec.get("bias_correlation_time_s")
        noise[str(stream)] = NoiseSpec(
            sample_period_s=period,
            per_sample_std=per_sample,
            white_std=white,
            bias_random_walk=walk,
            count_length=count,
            bias_correlation_time_s=None if correlation is None else float(correlation),
        )
    priors: dict[str, ParameterPrior] = {}
    for name, prior in (document.get("priors") or {}).items():
        if not isinstance(prior, Mapping) or set(prior) - {"mean", "std"}:
            raise ValueError(f"{source}: priors.{name} must be {{mean: …, std: …}}")
        priors[str(name)] = ParameterPrior(
            float(prior.get("mean", 0.0)), float(prior.get("std", 0.0))
        )
    walk_doc = {str(k): float(v) for k, v in (document.get("parameter_random_walk") or {}).items()}
    bad = [k for k, v in walk_doc.items() if not (np.isfinite(v) and v >= 0)]
    if bad:
        raise ValueError(f"{source}: parameter_random_walk {bad} must be finite and ≥ 0")
    correlation_doc = document.get("parameter_correlation_time_s") or {}
    if not isinstance(correlation_doc, Mapping):
        raise ValueError(f"{source}: parameter_correlation_time_s must be a mapping")
    try:
        correlation = {str(k): float(v) for k, v in correlation_doc.items()}
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{source}: parameter_correlation_time_s: numbers expected") from exc
    return Tuning(
        name=str(document.get("name", "file")),
        noise=noise,
        priors=priors,
        parameter_random_walk=walk_doc,
        parameter_correlation_time_s=correlation,
    )


TUNING_HEADER = """\
# fusion_arch tuning: what a filter ASSUMES about its sensors (tuning=file tuning.path=<this file>).
# Edit freely. Units: noise.<stream> figures are in the stream's unit per sample at
# sample_period_s (encoders m/s, gyro rad/s, accelerometer m/s^2, compass rad); count_length [m]
# is an encoder tick (0: white noise only); bias_random_walk [unit/s/sqrt(s)];
# priors: mean/std of the calibration parameters in correction form corrected = (1 + s)*raw + b
# (s dimensionless, b in the stream's unit; s_track: true track = (1 + s_track) * nominal);
# parameter_random_walk [unit/sqrt(s)]; parameter_correlation_time_s [s]: those parameters are
# Gauss-Markov about their prior mean (q = their random walk, stationary std q*sqrt(T/2)), e.g. the
# slow compass deflection of b_compass. The identification section records how each figure was
# obtained and is not read back.
"""


def save_tuning(tuning: Tuning, path: Path, provenance: Mapping[str, Any] | None = None) -> None:
    """Write ``tuning`` as an editable YAML (header comment with the units)."""
    import yaml

    text = yaml.safe_dump(tuning_document(tuning, provenance), sort_keys=False, allow_unicode=True)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(TUNING_HEADER + text, encoding="utf-8")


def load_tuning(path: Path) -> Tuning:
    """The Tuning of a YAML written by :func:`save_tuning` (ValueError: one line naming the fault)."""
    import yaml

    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ValueError(f"tuning.path={path}: cannot read ({exc.strerror or exc})") from exc
    try:
        document = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f"tuning.path={path}: not YAML ({str(exc).splitlines()[0]})") from exc
    return tuning_from_document(document, f"tuning.path={path}")
