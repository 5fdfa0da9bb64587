"""Sensor models: the common machinery and the :class:`SensorSuite` a sensor grade instantiates.

A sensor model turns the truth (common to all K Monte Carlo runs) into one :class:`Stream` with
values (K, N, d) on a timetable all runs share (docs/architecture.md §4, §5 "batch dimension").

**Timetable.** With nominal rate f, start offset t_off, latency τ_lat and timing jitter σ_j,

    t_k = t_truth,0 + t_off + k / f + j_k,    j_k ~ N(0, σ_j²) clipped to ±0.24 / f,

drawn from ``component_rng(seed, TIMETABLE_RUN, <stream>)`` and kept up to the truth end. The clip
keeps consecutive stamps between 0.52 / f and 1.48 / f apart: the timetable is strictly increasing,
and :func:`~fusion_arch.log.sample_intervals` (which takes a spacing above 1.5 / f for an outage
gap) never mistakes jitter for a gap, so consecutive interval-sensor windows stay contiguous.
Samples whose measurement window (interval sensors) or instant (instantaneous sensors) would lie
before the truth start are left out (the truth does not say what happened before it), and so are
the samples inside the outage windows [t_start, t_end] of the sensor's configuration and of the
``outages`` argument (a scenario's shared outages).

**What a sample measures.** An *interval* sensor (encoders, gyroscope, accelerometer) reports the
exact mean of its true quantity over (t_k − τ_lat − Δ_k, t_k − τ_lat], with Δ_k from
:func:`fusion_arch.log.sample_intervals`; an *instantaneous* sensor (magnetometer, compass) the
value at t_k − τ_lat. The true quantities are computed once per sensor and shared by all runs.

**Errors.** The true calibration parameters of a run are drawn from Gaussian priors
N(mean, std²) (:class:`ParameterPrior`, std 0 gives exactly the mean) and the raw reading is the
inverse of the correction ``corrected = (1 + s) · raw + b`` (docs/architecture.md §3), raw = (true − b)/(1 + s),
plus the sensor's white noise, bias drift and quantization; finally each sample is lost
independently with the dropout probability (NaN in that run).

**Reproducibility.** Run r draws only from ``component_rng(seed, r, <stream>)``, in a fixed order:
the priors (one standard normal each, in the order of :attr:`SensorModel.parameter_names`), the
model's own draws (:meth:`SensorModel._run_draws`, always drawn whatever the configuration), then
one uniform per sample for the dropouts. The runs are drawn one by one, the readings computed
vectorised over blocks of runs with elementwise arithmetic only, so a K-run call equals K
single-run calls bit for bit.

Sensor-model structure after Stone Soup's one-base-class-per-component design; noise terms follow
IEEE Std 952-1997 (Annex C) and El-Sheimy, Hou & Niu, "Analysis and modeling of inertial sensors
using Allan variance", IEEE Trans. Instrum. Meas. 57(1), 2008.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from fusion_arch.log import SENSOR_PARAMETERS, STREAM_COLUMNS, Stream, Truth, sample_intervals
from fusion_arch.rng import TIMETABLE_RUN, component_rng
from fusion_arch.scenarios.magnetic import MagneticEnvironment

#: Largest timing jitter as a fraction of the nominal period: spacings stay in [0.52, 1.48] periods,
#: so the timetable increases and sample_intervals' 1.5-period gap rule never fires on jitter.
JITTER_CLIP_PERIODS = 0.24
#: Readings are computed for blocks of runs of about this many values (bounds the temporaries).
_BLOCK_ELEMENTS = 1 << 19
#: Time tolerance [s] when deciding whether a window starts before the truth.
_TIME_TOLERANCE_S = 1e-9


# ---------------------------------------------------------------------------- argument checks
def _number(owner: str, name: str, value: Any, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"{owner}: {name} must be a number ({unit}), got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{owner}: {name} must be finite ({unit}), got {value!r}")
    return number


def check_nonnegative(owner: str, name: str, value: Any, unit: str) -> float:
    """``value`` as float; ValueError naming the argument unless it is a finite number ≥ 0."""
    number = _number(owner, name, value, unit)
    if number < 0:
        raise ValueError(f"{owner}: {name} must be >= 0 ({unit}), got {value!r}")
    return number


def check_positive(owner: str, name: str, value: Any, unit: str) -> float:
    """``value`` as float; ValueError naming the argument unless it is a finite number > 0."""
    number = _number(owner, name, value, unit)
    if number <= 0:
        raise ValueError(f"{owner}: {name} must be > 0 ({unit}), got {value!r}")
    return number


def check_finite(owner: str, name: str, value: Any, unit: str) -> float:
    """``value`` as float; ValueError naming the argument unless it is a finite number."""
    return _number(owner, name, value, unit)


def check_optional_positive(owner: str, name: str, value: Any, unit: str) -> float | None:
    """None stays None (feature off), else a finite number > 0."""
    return None if value is None else check_positive(owner, name, value, unit)


def check_windows(owner: str, name: str, windows: Any) -> tuple[tuple[float, float], ...]:
    """Outage windows: a list of [t_start_s, t_end_s] with t_start_s <= t_end_s."""
    if windows is None:
        return ()
    if isinstance(windows, str | bytes) or not isinstance(windows, Sequence):
        raise ValueError(
            f"{owner}: {name} must be a list of [t_start_s, t_end_s] windows, got {windows!r}"
        )
    parsed = []
    for window in windows:
        if isinstance(window, str | bytes) or not isinstance(window, Sequence) or len(window) != 2:
            raise ValueError(
                f"{owner}: {name} entries must be [t_start_s, t_end_s], got {window!r}"
            )
        start = check_finite(owner, f"{name} t_start_s", window[0], "s")
        end = check_finite(owner, f"{name} t_end_s", window[1], "s")
        if end < start:
            raise ValueError(
                f"{owner}: {name} window needs t_start_s <= t_end_s, got {list(window)!r}"
            )
        parsed.append((start, end))
    return tuple(sorted(parsed))


# ---------------------------------------------------------------------------- priors
@dataclass(frozen=True)
class ParameterPrior:
    """Gaussian prior N(mean, std²) of one calibration parameter, in the parameter's unit.

    Units are those of :data:`fusion_arch.log.SENSOR_PARAMETERS`: scale factors dimensionless,
    biases in their stream's unit (rad/s, m/s², rad). The simulator draws each run's true value
    from it; schemes initialise their parameter estimate and its variance from it.
    """

    mean: float = 0.0
    std: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "mean", check_finite("ParameterPrior", "mean", self.mean, "parameter unit")
        )
        object.__setattr__(
            self, "std", check_nonnegative("ParameterPrior", "std", self.std, "parameter unit")
        )

    @property
    def variance(self) -> float:
        return self.std**2

    @classmethod
    def from_config(cls, owner: str, name: str, value: Any) -> ParameterPrior:
        """A prior from a config mapping ``{mean: ..., std: ...}`` (or a ParameterPrior)."""
        if isinstance(value, ParameterPrior):
            return value
        if value is None:
            return cls()
        if not isinstance(value, Mapping) or not set(value) <= {"mean", "std"}:
            raise ValueError(
                f"{owner}: prior {name} must be a mapping {{mean: ..., std: ...}}, got {value!r}"
            )
        try:
            return cls(mean=value.get("mean", 0.0), std=value.get("std", 0.0))
        except ValueError as exc:
            raise ValueError(f"{owner}: prior {name}: {exc}") from None

    def draw(self, rng: np.random.Generator) -> float:
        """One sample (always consumes exactly one standard normal of ``rng``)."""
        return self.mean + self.std * float(rng.standard_normal())

    def as_dict(self) -> dict[str, float]:
        return {"mean": self.mean, "std": self.std}


# ---------------------------------------------------------------------------- shared helpers
def quantize(values: np.ndarray, step: float) -> np.ndarray:
    """Round to the nearest multiple of ``step``, in place (step 0: unchanged); returns ``values``."""
    if step > 0:
        values /= step
        np.round(values, out=values)
        values *= step
    return values


def bias_drift(
    t: np.ndarray,
    increments: np.ndarray,
    random_walk_std_per_sqrt_s: float,
    correlation_time_s: float | None,
) -> np.ndarray:
    """(K, N, ...) bias drift β at the samples t (N,), β = 0 at the first sample.

    ``increments`` (K, N, ...) are standard normals (index 0 unused); they are overwritten by the
    drift, which is returned (no (K, N) temporaries). With intensity q of the
    white driving noise (IEEE Std 952-1997 "rate random walk" coefficient K for a gyroscope):

    * correlation_time_s None: random walk, β_k = β_{k−1} + q √(t_k − t_{k−1}) n_k;
    * correlation_time_s T_c: first-order Gauss–Markov dβ/dt = −β/T_c + w, discretised exactly,
      β_k = φ_k β_{k−1} + q √(T_c/2 · (1 − φ_k²)) n_k with φ_k = exp(−(t_k − t_{k−1})/T_c);
      its steady-state standard deviation is q √(T_c/2) (the "bias instability" level), and for
      lags ≪ T_c it behaves like the random walk of the same q.
    """
    drift = increments
    if drift.shape[1] == 0:
        return drift
    drift[:, 0] = 0.0
    if random_walk_std_per_sqrt_s == 0:
        drift[:, 1:] = 0.0
        return drift
    dt = np.diff(t).reshape((-1,) + (1,) * (increments.ndim - 2))
    if correlation_time_s is None:
        drift[:, 1:] *= random_walk_std_per_sqrt_s * np.sqrt(dt)
        return np.cumsum(drift, axis=1, out=drift)
    phi = np.exp(-dt / correlation_time_s)
    gain = random_walk_std_per_sqrt_s * np.sqrt(0.5 * correlation_time_s * (1.0 - phi**2))
    for k in range(1, t.size):
        drift[:, k] = phi[k - 1] * drift[:, k - 1] + gain[k - 1] * drift[:, k]
    return drift


@dataclass(frozen=True)
class SimulationInput:
    """What a sensor model reads: the truth, the magnetic field and the robot's nominal geometry."""

    truth: Truth
    environment: MagneticEnvironment | None
    nominal_track_width_m: float


@dataclass(frozen=True)
class Draw:
    """One per-run random array a model needs: key, shape (without K), 'normal' or 'uniform'."""

    key: str
    shape: tuple[int, ...]
    kind: str = "normal"


@dataclass(frozen=True)
class NoiseSpec:
    """What a sensor model states about its own errors, in reading units (typed, for tuning).

    ``per_sample_std`` (d,): std of one sample at the nominal period, every white term and the
    quantization included (:meth:`SensorModel.measurement_noise_std`); ``white_std`` (d,): the part
    that is white from sample to sample (for a counting sensor, without the count quantization);
    ``count_length``: the length of one count of a counting sensor (encoder tick [m]; its errors
    telescope over consecutive samples), 0 otherwise; ``bias_random_walk`` (d,) [unit/√s] and
    ``bias_correlation_time_s`` (None: random walk); ``sample_period_s`` [s].
    """

    sample_period_s: float
    per_sample_std: np.ndarray
    white_std: np.ndarray
    bias_random_walk: np.ndarray
    count_length: float = 0.0
    bias_correlation_time_s: float | None = None

    @property
    def noise_density(self) -> np.ndarray:
        """(d,) [unit·√s]: per-sample std times √period (white rate noise density)."""
        return self.per_sample_std * np.sqrt(self.sample_period_s)


@dataclass(frozen=True)
class SensorOutput:
    """One sensor's simulation result for K runs."""

    stream: Stream
    parameters: dict[str, np.ndarray]
    tracks: dict[str, np.ndarray]


# ---------------------------------------------------------------------------- sensor model base
class SensorModel(ABC):
    """Base class of the five sensor models (timetable, per-run draws, dropouts, accessors).

    Subclasses set :attr:`stream_name`, :attr:`averaging`, :attr:`parameter_names` and implement
    :meth:`_true_quantities` (shared by all runs), :meth:`_run_draws`, :meth:`_readings` and
    :meth:`measurement_noise_std`.

    Args:
        rate_hz: nominal sample rate f [Hz].
        latency_s: constant delay between what is measured and its timestamp [s].
        start_offset_s: time of the first nominal sample after the truth start [s].
        jitter_s: standard deviation of the timestamp jitter [s] (clipped to ±0.24 / f).
        dropout_probability: probability in [0, 1) that a run loses a sample.
        outage_windows_s: [[t_start_s, t_end_s], ...] in which the sensor delivers nothing.
        priors: parameter name -> ``{mean, std}`` (subclasses pass their named prior arguments).
    """

    stream_name: ClassVar[str]
    #: the name its random numbers are keyed by (``component_rng``); None: ``stream_name``. A
    #: reference sensor that produces a stream's kind of reading draws independently of it.
    rng_component: ClassVar[str | None] = None
    averaging: ClassVar[str]  # "interval" or "instant"
    parameter_names: ClassVar[tuple[str, ...]] = ()
    #: Gauss–Markov correlation time of the bias drift [s]; None: random walk (or no drift)
    bias_correlation_time_s: float | None = None

    def __init__(
        self,
        rate_hz: float,
        latency_s: float = 0.0,
        start_offset_s: float = 0.0,
        jitter_s: float = 0.0,
        dropout_probability: float = 0.0,
        outage_windows_s: Sequence[Sequence[float]] | None = None,
        priors: Mapping[str, Any] | None = None,
    ) -> None:
        owner = type(self).__name__
        self.rate_hz = check_positive(owner, "rate_hz", rate_hz, "Hz")
        self.latency_s = check_nonnegative(owner, "latency_s", latency_s, "s")
        self.start_offset_s = check_nonnegative(owner, "start_offset_s", start_offset_s, "s")
        self.jitter_s = check_nonnegative(owner, "jitter_s", jitter_s, "s")
        p = check_nonnegative(
            owner, "dropout_probability", dropout_probability, "probability in [0, 1)"
        )
        if p >= 1:
            raise ValueError(
                f"{owner}: dropout_probability must be in [0, 1), got {dropout_probability!r}"
            )
        self.dropout_probability = p
        self.outage_windows_s = check_windows(owner, "outage_windows_s", outage_windows_s)
        priors = dict(priors or {})
        unknown = set(priors) - set(self.parameter_names)
        if unknown:
            raise ValueError(
                f"{owner}: unknown priors {sorted(unknown)}; allowed: {list(self.parameter_names)}"
            )
        self._priors = {
            n: ParameterPrior.from_config(owner, n, priors.get(n)) for n in self.parameter_names
        }

    # ------------------------------------------------------------------ descriptive accessors
    @property
    def columns(self) -> tuple[str, ...]:
        return STREAM_COLUMNS[self.stream_name][0]

    @property
    def dimension(self) -> int:
        return len(self.columns)

    @property
    def sample_period_s(self) -> float:
        """Nominal period 1 / rate_hz [s]."""
        return 1.0 / self.rate_hz

    def parameter_priors(self) -> dict[str, ParameterPrior]:
        """Priors of this sensor's calibration parameters (names of SENSOR_PARAMETERS)."""
        return dict(self._priors)

    @abstractmethod
    def measurement_noise_std(self, interval_s: float | None = None) -> np.ndarray:
        """(d,) per-sample white measurement noise std in reading units (quantization included).

        For interval sensors the noise of an interval mean depends on the interval length
        ``interval_s`` (default: the nominal period).
        """

    def measurement_noise_covariance(self, interval_s: float | None = None) -> np.ndarray:
        """(d, d) diagonal covariance of :meth:`measurement_noise_std`."""
        return np.diag(self.measurement_noise_std(interval_s) ** 2)

    def bias_random_walk_std_per_sqrt_s(self) -> np.ndarray:
        """(d,) intensity of the bias random walk [reading unit / √s]; zero: no bias drift."""
        return np.zeros(self.dimension)

    def noise_spec(self) -> NoiseSpec:
        """The model's own noise figures (:class:`NoiseSpec`); what a matched tuning reads."""
        std = self.measurement_noise_std()
        return NoiseSpec(
            sample_period_s=self.sample_period_s,
            per_sample_std=std,
            white_std=std,
            bias_random_walk=self.bias_random_walk_std_per_sqrt_s(),
            bias_correlation_time_s=self.bias_correlation_time_s,
        )

    def _interval(self, interval_s: float | None) -> float:
        if interval_s is None:
            return self.sample_period_s
        return check_positive(type(self).__name__, "interval_s", interval_s, "s")

    def stream_attrs(self) -> dict[str, Any]:
        """JSON-able description stored with the stream."""
        return {
            "model": f"{type(self).__module__}.{type(self).__qualname__}",
            "rate_hz": self.rate_hz,
            "latency_s": self.latency_s,
            "averaging": self.averaging,
            "start_offset_s": self.start_offset_s,
            "jitter_s": self.jitter_s,
            "dropout_probability": self.dropout_probability,
            "measurement_noise_std": self.measurement_noise_std().tolist(),
            "bias_random_walk_std_per_sqrt_s": self.bias_random_walk_std_per_sqrt_s().tolist(),
            "parameter_priors": {n: p.as_dict() for n, p in self._priors.items()},
            **self._extra_attrs(),
        }

    def _extra_attrs(self) -> dict[str, Any]:
        return {}

    # ------------------------------------------------------------------ timetable
    def timetable(
        self,
        truth: Truth,
        seed: int,
        outages: Sequence[Sequence[float]] = (),
    ) -> np.ndarray:
        """(N,) sample times shared by all runs (see the module docstring)."""
        t0, t_end = float(truth.t[0]), float(truth.t[-1])
        period = self.sample_period_s
        first = t0 + self.start_offset_s
        count = max(math.floor((t_end - first) * self.rate_hz) + 2, 0)
        rng = component_rng(seed, TIMETABLE_RUN, self.rng_component or self.stream_name)
        clip = JITTER_CLIP_PERIODS * period
        jitter = np.clip(self.jitter_s * rng.standard_normal(count), -clip, clip)
        t = first + np.arange(count) / self.rate_hz + jitter
        earliest = self.latency_s + (period if self.averaging == "interval" else 0.0)
        keep = (t <= t_end) & (t - earliest >= t0 - _TIME_TOLERANCE_S)
        for start, end in (*self.outage_windows_s, *outages):
            keep &= ~((t >= start) & (t <= end))
        return t[keep]

    def measurement_windows(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(start, end) of each sample's measurement window; start == end for instant sensors."""
        end = t - self.latency_s
        if self.averaging == "instant":
            return end, end
        return end - sample_intervals(t, self.rate_hz), end

    # ------------------------------------------------------------------ simulation
    def simulate(
        self,
        truth: Truth,
        environment: MagneticEnvironment | None,
        nominal_track_width_m: float,
        seed: int,
        run_indices: Sequence[int],
        outages: Sequence[Sequence[float]] = (),
    ) -> SensorOutput:
        """K = len(run_indices) runs of this sensor on one timetable."""
        inputs = SimulationInput(truth, environment, float(nominal_track_width_m))
        t = self.timetable(truth, seed, outages)
        true = self._true_quantities(inputs, t)
        runs = [int(r) for r in run_indices]
        # Blocks of runs bound the temporaries (cache- and memory-friendly for long logs); the
        # arithmetic is elementwise, so the blocking does not change a single bit.
        block = max(1, _BLOCK_ELEMENTS // max(1, t.size * self.dimension))
        values = np.empty((len(runs), t.size, self.dimension))
        parameters: dict[str, np.ndarray] = {name: np.empty(len(runs)) for name in self._priors}
        tracks: dict[str, np.ndarray] = {}
        for first in range(0, len(runs), block):
            rows = slice(first, first + block)
            block_parameters, draws, lost = self._draw_runs(seed, runs[rows], t.size)
            block_values, block_tracks = self._readings(inputs, t, true, block_parameters, draws)
            np.copyto(block_values, np.nan, where=lost[..., None])
            values[rows] = block_values
            for name, value in block_parameters.items():
                parameters[name][rows] = value
            for name, track in block_tracks.items():
                tracks.setdefault(name, np.empty((len(runs), t.size)))[rows] = track
        stream = Stream(t=t, values=values, attrs=self.stream_attrs())
        stream.validate(self.stream_name)
        return SensorOutput(stream=stream, parameters=parameters, tracks=tracks)

    def _draw_runs(
        self, seed: int, run_indices: Sequence[int], n: int
    ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], np.ndarray]:
        k = len(run_indices)
        specs = self._run_draws(n)
        parameters = {name: np.empty(k) for name in self._priors}
        draws = {d.key: np.empty((k, *d.shape)) for d in specs}
        lost = np.empty((k, n), dtype=bool)
        for i, run in enumerate(run_indices):
            rng = component_rng(seed, int(run), self.rng_component or self.stream_name)
            for name, prior in self._priors.items():
                parameters[name][i] = prior.draw(rng)
            for d in specs:
                if d.kind == "normal":
                    rng.standard_normal(out=draws[d.key][i])
                else:
                    rng.random(out=draws[d.key][i])
            lost[i] = rng.random(n) < self.dropout_probability
        return parameters, draws, lost

    @abstractmethod
    def _true_quantities(self, inputs: SimulationInput, t: np.ndarray) -> dict[str, np.ndarray]:
        """The true quantities at the samples (N, ...), shared by all runs."""

    @abstractmethod
    def _run_draws(self, n: int) -> list[Draw]:
        """The random arrays one run needs besides its parameters and dropouts."""

    @abstractmethod
    def _readings(
        self,
        inputs: SimulationInput,
        t: np.ndarray,
        true: dict[str, np.ndarray],
        parameters: dict[str, np.ndarray],
        draws: dict[str, np.ndarray],
    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(values (K, N, d), parameter tracks name -> (K, N)) from the shared truth and draws."""


# ---------------------------------------------------------------------------- the suite
class SensorSuite:
    """A sensor grade: sensor models keyed by the stream they produce, Hydra-instantiable.

    ``conf/sensors/<grade>.yaml``::

        _target_: fusion_arch.sensors.base.SensorSuite
        _convert_: all
        name: mems_2012
        gyro:
          _target_: fusion_arch.sensors.gyroscope.Gyroscope
          rate_hz: 100.0
          ...

    Every keyword besides ``name`` and ``reference`` is a stream name (``encoders``, ``gyro``, …)
    with the model that produces it, or null for a sensor the grade lacks; a model must produce
    the stream it is given for. Streams keep the order they are given in.

    ``reference``: a position-fix model (:class:`~fusion_arch.sensors.position_fix.ReferenceFix`,
    e.g. GPS) whose fixes become the log's per-run :class:`~fusion_arch.log.Reference` — what
    a recorded log's GPS is: scored against (``metrics.against=reference``), never seen by a
    scheme.
    """

    def __init__(
        self, name: str, reference: SensorModel | None = None, **models: SensorModel | None
    ) -> None:
        if not isinstance(name, str) or not name:
            raise ValueError(f"SensorSuite: name must be a non-empty string, got {name!r}")
        self.name = name
        if reference is not None and (
            not isinstance(reference, SensorModel) or reference.stream_name != "position_fix"
        ):
            raise ValueError(
                f"SensorSuite {name!r}: reference must be a position-fix model"
                f" (fusion_arch.sensors.position_fix.ReferenceFix) or null,"
                f" got {type(reference).__name__}"
            )
        self.reference = reference
        for stream, model in models.items():
            if model is None:
                continue
            if not isinstance(model, SensorModel) or model.stream_name != stream:
                raise ValueError(
                    f"SensorSuite {name!r}: {stream} must be a sensor model for stream "
                    f"{stream!r} or null, got {type(model).__name__}"
                )
        self._models = {s: m for s, m in models.items() if m is not None}

    @property
    def sensors(self) -> dict[str, SensorModel]:
        """Stream name -> model, for the streams the suite has."""
        return dict(self._models)

    def has(self, stream: str) -> bool:
        return stream in self.sensors

    def __getitem__(self, stream: str) -> SensorModel:
        sensors = self.sensors
        if stream not in sensors:
            raise KeyError(
                f"sensor suite {self.name!r} has no {stream!r}; "
                f"it has {', '.join(sensors) or 'none'}"
            )
        return sensors[stream]

    def parameter_priors(self) -> dict[str, ParameterPrior]:
        """Priors of every SENSOR_PARAMETERS entry whose stream the suite has (paper order)."""
        priors: dict[str, ParameterPrior] = {}
        for model in self.sensors.values():
            priors.update(model.parameter_priors())
        return {name: priors[name] for name in SENSOR_PARAMETERS if name in priors}

    def simulate(
        self,
        truth: Truth,
        environment: MagneticEnvironment | None,
        nominal_track_width_m: float,
        seed: int,
        run_indices: Sequence[int],
        outages: Mapping[str, Sequence[Sequence[float]]] | None = None,
    ) -> tuple[dict[str, Stream], dict[str, np.ndarray], dict[str, np.ndarray]]:
        """Streams, true parameters name -> (K,) and drifting-parameter tracks name -> (K, N).

        ``outages``: stream name -> [[t_start_s, t_end_s], ...] removed from that stream's
        timetable (shared by all runs); entries for streams the suite lacks are ignored.
        """
        owner = f"SensorSuite {self.name!r}"
        check_positive(owner, "nominal_track_width_m", nominal_track_width_m, "m")
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ValueError(f"{owner}: seed must be a non-negative integer, got {seed!r}")
        runs = [int(r) for r in run_indices]
        if not runs or min(runs) < 0:
            raise ValueError(
                f"{owner}: run_indices must be a non-empty list of non-negative integers, "
                f"got {run_indices!r}"
            )
        shared_outages = dict(outages or {})
        unknown = set(shared_outages) - set(STREAM_COLUMNS)
        if unknown:
            raise ValueError(
                f"{owner}: outages name unknown streams {sorted(unknown)}; "
                f"allowed: {', '.join(STREAM_COLUMNS)}"
            )
        needs_field = [s for s in ("magnetometer", "compass") if self.has(s)]
        if needs_field and environment is None:
            raise ValueError(
                f"{owner}: {' and '.join(needs_field)} need a MagneticEnvironment, got None"
            )
        streams: dict[str, Stream] = {}
        parameters: dict[str, np.ndarray] = {}
        tracks: dict[str, np.ndarray] = {}
        for stream_name, model in self.sensors.items():
            windows = check_windows(
                owner, f"outages[{stream_name!r}]", shared_outages.get(stream_name)
            )
            out = model.simulate(
                truth, environment, nominal_track_width_m, int(seed), runs, windows
            )
            streams[stream_name] = out.stream
            parameters.update(out.parameters)
            tracks.update(out.tracks)
        return streams, parameters, tracks

    def simulate_reference(
        self, truth: Truth, seed: int, run_indices: Sequence[int]
    ) -> Stream | None:
        """The reference sensor's fixes (K, R, 2) on its timetable, or None without one."""
        if self.reference is None:
            return None
        runs = [int(r) for r in run_indices]
        return self.reference.simulate(truth, None, 1.0, int(seed), runs).stream
