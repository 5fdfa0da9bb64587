"""Scheme: one Kalman-filter integration architecture (or a baseline) turning a SensorLog into an Estimate.

Taxonomy (Sasiadek & Hartana 2000; Maybeck 1979 §6.8; Nasir & Roth 2012 §4):

* **direct** schemes filter the *total* state (pose, velocities); the filter is the navigation
  loop, so it must iterate fast enough to follow the robot's dynamics;
* **indirect** schemes filter the *errors* of navigation equations that run outside the filter at
  sensor rate; the filter only sees sensor *differences*, whose dynamics are slow, which is why
  they are claimed to tolerate low filter rates. *Feedback*: the estimated errors correct the
  navigation and the sensor parameters, and the error state is reset. *Feed-forward*: the
  estimated errors are only added to the output; the navigation drifts, and its linearisation
  with it;
* **baseline** schemes run the navigation equations without a filter.

Every scheme shares the sensor correction form, the navigation equations (``fusion_arch.nav``),
the models (``fusion_arch.models``), the filter kernels (``fusion_arch.filters``, chosen by
``filter.backend``) and the compass gate; a comparison therefore isolates the architecture.

**The one filtering loop** (:class:`FilteringScheme`): ``plan`` first does what depends only on
the log's inputs and the filter intervals (the direct schemes' interval means of the readings,
in one vectorised pass); then, per filter interval (a block of navigation steps,
:func:`~fusion_arch.nav.preintegration.filter_blocks`):

1. ``navigate`` — what runs at sensor rate outside the filter (the indirect schemes' navigation
   equations; nothing for the direct ones);
2. ``predict`` — the transition model over the interval (kernel ``predict``); returns the
   :class:`~fusion_arch.models.base.BlockContext` the measurement models read; before it, the
   Gauss–Markov parameters of the tuning (``Tuning.parameter_correlation_time_s``, e.g. a
   compass deflection) decay towards their prior mean over the interval — exact as a separate
   step, for no other state's transition reads them;
3. measure — every declared :class:`~fusion_arch.models.base.MeasurementModel` gives its rows;
4. gate — the compass rows, by name (:mod:`fusion_arch.filters.gating`);
5. update — one kernel update (sequential or joint, ``filter.sequential_update``);
   the parameter estimates are then projected onto their physical intervals
   (``filter.parameter_bounds``, :mod:`fusion_arch.nav.parameter_bounds`), each clip counted;
6. ``correct`` — what the estimate does to the navigation and the output (feedback, feed-forward,
   pose advance); the record of the update follows.

A scheme may also offer the whole loop as one compiled call (:meth:`FilteringScheme.compiled_loop`,
``filter.compiled_loop``; :mod:`fusion_arch.schemes.compiled`: every filtering scheme),
made of the same kernels and used only where none of the hooks it writes again
is overridden; the Python loop (:meth:`FilteringScheme._python_loop`) is its reference.

A scheme declares its kind, its state layout (named slices), the streams it uses and its
measurement models (:meth:`Scheme.description`); the cost model, the report and the contract
tests read that, and nothing is keyed by a scheme's name.

A scheme is built from its YAML (``conf/scheme/<name>.yaml``: ``_target_`` plus scheme options)
and the shared parts injected by the runner: :class:`FilterSettings`, the
:class:`~fusion_arch.gating.CompassGate` and the :class:`~fusion_arch.tuning.Tuning` (what the
filter assumes about its sensors: priors and noise levels, never their true errors). It never
reads truth: :meth:`Scheme.run` strips it from the log before the scheme sees it.
"""

from __future__ import annotations

import abc
import functools
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from types import MappingProxyType, ModuleType
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from fusion_arch.errors import SchemeInputError
from fusion_arch.estimate import Estimate
from fusion_arch.filters import make_backend
from fusion_arch.filters.base import KalmanBackend, UpdateResult
from fusion_arch.filters.gating import CompassDecisions, gate_compass_rows
from fusion_arch.gating import CompassGate, GatingError
from fusion_arch.log import SensorLog
from fusion_arch.models.base import (
    POSE_MEASUREMENTS,
    BlockContext,
    MeasurementModel,
    MeasurementRows,
    StateLayout,
)
from fusion_arch.nav.direct_model import AggregatedReadings, aggregate_intervals
from fusion_arch.nav.parameter_bounds import ParameterBounds
from fusion_arch.nav.parameters import PARAMETER_NAMES
from fusion_arch.nav.preintegration import NavInputs, filter_blocks, preintegrate
from fusion_arch.tuning import Tuning

if TYPE_CHECKING:  # numba: the compiled module is imported on first use
    from fusion_arch.schemes.compiled import SharedArguments

#: Scheme kinds (see the module docstring).
KINDS = ("direct", "indirect", "baseline")


class SchemeError(SchemeInputError):
    """The scheme cannot run on this log or with these settings. The message is one line."""


@dataclass(frozen=True)
class FilterSettings:
    """The filter's iteration rate [Hz], its kernel backend, the update form, the output
    decimation ``record_every`` (the Estimate keeps every N-th sample of the output track and of
    the per-update records, and always the last one; 1: everything; see :class:`Decimation`),
    the physical ``parameter_bounds`` every parameter estimate is projected onto, and
    ``compiled_loop``: run the whole loop as one compiled call where the scheme has one
    (:meth:`FilteringScheme.compiled_loop`; the Python loop is its reference)."""

    rate_hz: float
    backend: KalmanBackend
    sequential_update: bool = True
    record_every: int = 1
    parameter_bounds: ParameterBounds = field(default_factory=ParameterBounds.physical)
    compiled_loop: bool = True

    @classmethod
    def from_config(
        cls,
        rate_hz: float,
        backend: str = "numpy",
        sequential_update: bool = True,
        record_every: int = 1,
        parameter_bounds: Mapping[str, Any] = MappingProxyType({}),
        compiled_loop: bool = True,
    ) -> FilterSettings:
        """``parameter_bounds``: name → [low, high] or null replacing the defaults
        (:class:`ParameterBounds`); not given: the defaults."""
        rate = float(rate_hz)
        if not (np.isfinite(rate) and rate > 0):
            raise SchemeError(f"filter.rate_hz must be a positive number of hertz, got {rate_hz!r}")
        if isinstance(record_every, bool) or int(record_every) != record_every or record_every < 1:
            raise SchemeError(
                f"filter.record_every must be a whole number >= 1, got {record_every!r}"
            )
        try:
            bounds = ParameterBounds.from_mapping(parameter_bounds)
        except ValueError as exc:
            raise SchemeError(str(exc)) from exc
        return cls(
            rate_hz=rate,
            backend=make_backend(str(backend)),
            sequential_update=bool(sequential_update),
            record_every=int(record_every),
            parameter_bounds=bounds,
            compiled_loop=bool(compiled_loop),
        )


@dataclass(frozen=True)
class SchemeDescription:
    """What a scheme declares about itself (read by the cost model, the report, the tests).

    ``kind``: one of :data:`KINDS`; ``state``: the filter state layout (None for baselines);
    ``streams``: the streams it uses; ``measurement_rows``: names of the rows every update has
    (compass rows come on top, one per compass sample); ``propagates_error_mean``: the filter
    propagates a non-zero error mean (feed-forward); ``step_operations``: extra per navigation
    step work of a baseline (e.g. gyrodometry's rate comparison), in flops.
    """

    kind: str
    state: StateLayout | None
    streams: tuple[str, ...]
    measurement_rows: tuple[str, ...] = ()
    propagates_error_mean: bool = False
    step_operations: int = 0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"scheme kind must be one of {KINDS}, got {self.kind!r}")

    @property
    def state_dim(self) -> int:
        return 0 if self.state is None else self.state.size


class Scheme(abc.ABC):
    """Base class of all schemes. Subclasses implement :meth:`_estimate` and :meth:`description`."""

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
        tuning: Tuning,
    ) -> None:
        self.name = name
        self.filter_settings = filter_settings
        self.gating = gating
        self.tuning = tuning

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, rate_hz={self.filter_settings.rate_hz})"

    @property
    def streams(self) -> tuple[str, ...]:
        return self.required_streams + self.optional_streams

    @abc.abstractmethod
    def description(self) -> SchemeDescription:
        """Kind, state layout, streams and measurement rows of the scheme."""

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
        if log.has("compass") and "compass" in self.streams:
            try:
                self.gating.for_log(log).check_log(log)
            except GatingError as exc:
                raise SchemeError(str(exc)) from exc

    def prepare(self) -> None:
        """Load what the first run would otherwise load inside its own timing (:meth:`_load`),
        then settle the heap (:func:`fusion_arch.jit.settle_heap`: what was loaded leaves the
        garbage collector's generations), so that CPU time measured around :meth:`run` is the
        estimate's."""
        from fusion_arch.jit import settle_heap

        self._load()
        settle_heap()

    def _load(self) -> None:
        """The compiled navigation, error-model and model kernels
        (:mod:`fusion_arch.nav.compiled`) and those of :mod:`fusion_arch.filters.compiled` the
        loop and the compass gate use whatever the backend — loaded for every scheme; the
        backend's kernels."""
        from fusion_arch.filters.compiled import warm_up as warm_up_filters
        from fusion_arch.nav.compiled import warm_up

        warm_up()
        warm_up_filters()
        if self.uses_filter:
            self.filter_settings.backend.prepare()

    def run(self, log: SensorLog) -> Estimate:
        """Estimate the K runs of a log; truth, if present, is removed first."""
        self.check_log(log)
        started = time.perf_counter()
        estimate = self._estimate(log.without_truth())
        timing = dict(estimate.timing)
        timing["total"] = time.perf_counter() - started
        return Estimate(
            **{**estimate.__dict__, "timing": timing, "description": self.description()}
        )

    @abc.abstractmethod
    def _estimate(self, log: SensorLog) -> Estimate:
        """The scheme proper."""


@dataclass(frozen=True)
class Decimation:
    """Which samples of a grid of ``size`` are kept: every ``every``-th from the first, and the
    last. ``position`` (size,) maps a grid index to its row in the kept arrays (−1: dropped)."""

    size: int
    every: int

    @functools.cached_property
    def kept(self) -> np.ndarray:
        """(S,) the kept grid indices, increasing."""
        kept = np.arange(0, self.size, self.every)
        if self.size and kept[-1] != self.size - 1:
            kept = np.append(kept, self.size - 1)
        return kept

    @functools.cached_property
    def position(self) -> np.ndarray:
        position = np.full(self.size, -1, dtype=np.intp)
        position[self.kept] = np.arange(self.kept.size)
        return position

    def select(self, index: slice | int) -> tuple[np.ndarray, np.ndarray]:
        """(rows in the kept arrays, positions within ``index``) of the kept samples a grid
        slice or index covers."""
        indices = np.arange(self.size)[index]
        indices = np.atleast_1d(indices)
        rows = self.position[indices]
        inside = np.flatnonzero(rows >= 0)
        return rows[inside], inside


class DecimatedTrack:
    """A (K, T, …) array written as if full (``track[:, index] = value`` with a grid slice or
    index), holding only the samples a :class:`Decimation` keeps (memory linear in the kept
    samples, not in T)."""

    def __init__(self, decimation: Decimation, values: np.ndarray) -> None:
        self.decimation = decimation
        self.values = values

    def __setitem__(self, key: tuple[slice, slice | int], value: np.ndarray) -> None:
        runs, index = key
        if runs != slice(None):
            raise IndexError("DecimatedTrack takes [:, grid index or slice]")
        rows, inside = self.decimation.select(index)
        if rows.size == 0:
            return
        value = np.asarray(value)
        if isinstance(index, slice):
            grid = np.arange(self.decimation.size)[index].size
            value = np.broadcast_to(value, (self.values.shape[0], grid, *self.values.shape[2:]))
            self.values[:, rows] = value[:, inside]
        else:
            self.values[:, rows[0]] = value


@dataclass
class Output:
    """The output pose track a filtering scheme fills as it runs: times (T,), pose (K, T, 3),
    degraded (K, T); T is the navigation grid or the update grid (:meth:`FilteringScheme.output_times`).
    With a decimation (``record_every`` > 1) ``pose`` and ``degraded`` are
    :class:`DecimatedTrack` s written with full-grid indices, and ``t`` holds the kept times."""

    t: np.ndarray
    pose: np.ndarray | DecimatedTrack
    degraded: np.ndarray | DecimatedTrack

    @classmethod
    def allocate(cls, t: np.ndarray, runs: int, every: int = 1) -> Output:
        if every == 1:
            return cls(
                t=t,
                pose=np.empty((runs, t.size, 3)),
                degraded=np.zeros((runs, t.size), dtype=bool),
            )
        decimation = Decimation(t.size, every)
        size = decimation.kept.size
        return cls(
            t=t[decimation.kept],
            pose=DecimatedTrack(decimation, np.empty((runs, size, 3))),
            degraded=DecimatedTrack(decimation, np.zeros((runs, size), dtype=bool)),
        )

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(pose, degraded) as arrays of the kept samples."""
        pose, degraded = self.pose, self.degraded
        return (
            pose.values if isinstance(pose, DecimatedTrack) else pose,
            degraded.values if isinstance(degraded, DecimatedTrack) else degraded,
        )


class Record:
    """Per-update outputs of a filtering scheme, filled as it runs, then turned into an Estimate.

    With ``every`` > 1 only the updates a :class:`Decimation` keeps are stored (``record`` of
    another update returns at once, before any arithmetic)."""

    def __init__(self, runs: int, updates: int, every: int = 1) -> None:
        n = len(PARAMETER_NAMES)
        self.decimation = Decimation(updates, every)
        kept = updates if every == 1 else self.decimation.kept.size
        self.pose_covariance = np.empty((runs, kept, 3, 3))
        self.parameters = np.empty((runs, kept, n))
        self.parameter_std = np.empty((runs, kept, n))
        self.nis = np.full((runs, kept), np.nan)
        self.nis_dof = np.zeros((runs, kept))

    def keeps(self, m: int) -> bool:
        """Update m is stored."""
        return self.decimation.every == 1 or self.decimation.position[m] >= 0

    def record(
        self,
        m: int,
        pose_covariance: np.ndarray,
        parameters: np.ndarray,
        parameter_variance: np.ndarray,
        nis: np.ndarray,
        used: np.ndarray,
    ) -> None:
        """Store update m: pose covariance (K, 3, 3), parameters and their variances (K, 10),
        the update's NIS (K,) and the number of scalar measurements it used (K,)."""
        if self.decimation.every != 1:
            m = int(self.decimation.position[m])
        self.pose_covariance[:, m] = pose_covariance
        self.parameters[:, m] = parameters
        self.parameter_std[:, m] = np.sqrt(np.clip(parameter_variance, 0, None))
        self.nis[:, m] = np.where(used > 0, nis, np.nan)
        self.nis_dof[:, m] = used


@dataclass
class Belief:
    """The filter's state between updates: mean (K, n), covariance (K, n, n), and whatever else
    a scheme carries (navigation state, parameters, …) in ``extra``."""

    mean: np.ndarray
    covariance: np.ndarray
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Interval:
    """One filter interval: its index, nav-step slice, the block's inputs, and output index."""

    index: int
    steps: slice
    block: NavInputs


#: (belief, inputs, blocks, decisions, output, record) -> ((K,) healthy, (K,) bound hits)
CompiledLoop = Callable[
    [Belief, NavInputs, Sequence[slice], CompassDecisions, Output, Record],
    tuple[np.ndarray, np.ndarray],
]


class FilteringScheme(Scheme):
    """A scheme with a Kalman filter: the one filtering loop (module docstring) and its hooks."""

    #: the filter state layout
    layout: ClassVar[StateLayout]
    #: "direct" or "indirect"
    kind: ClassVar[str]

    #: the scheme's own measurement models, in order (set by the subclass's constructor)
    core_models: tuple[MeasurementModel, ...]
    #: the registered pose measurements the scheme fuses (None: every one its tuning knows)
    pose_measurement_streams: ClassVar[tuple[str, ...] | None] = None

    @functools.cached_property
    def pose_models(self) -> tuple[MeasurementModel, ...]:
        """Every registered pose measurement (position fixes, …) whose stream the tuning knows
        and the scheme accepts (:attr:`pose_measurement_streams`)."""
        accepted = self.pose_measurement_streams
        return tuple(
            factory(self.tuning)
            for stream, factory in POSE_MEASUREMENTS.items()
            if self.tuning.stream_noise(stream) is not None
            and (accepted is None or stream in accepted)
        )

    @property
    def measurement_models(self) -> tuple[MeasurementModel, ...]:
        """The models whose rows every update stacks, in order: the scheme's, then the pose
        measurements."""
        return (*self.core_models, *self.pose_models)

    @property
    def streams(self) -> tuple[str, ...]:
        return (
            self.required_streams
            + self.optional_streams
            + tuple(m.stream for m in self.pose_models)
        )

    #: the filter carries a non-zero error mean between updates (feed-forward)
    propagates_error_mean: ClassVar[bool] = False

    def description(self) -> SchemeDescription:
        return SchemeDescription(
            kind=self.kind,
            state=self.layout,
            streams=self.streams,
            measurement_rows=tuple(n for m in self.measurement_models for n in m.row_names),
            propagates_error_mean=self.propagates_error_mean,
        )

    # ------------------------------------------------------------------ hooks
    @abc.abstractmethod
    def start(self, log: SensorLog, inputs: NavInputs) -> Belief:
        """The belief at the log's start: declared initial pose, priors from the tuning."""

    def plan(self, belief: Belief, inputs: NavInputs, blocks: Sequence[slice]) -> None:
        """Before the loop: work that depends only on the inputs and the filter intervals,
        kept in ``belief.extra`` (default: none)."""

    def navigate(self, belief: Belief, interval: Interval) -> Any:
        """Work outside the filter at sensor rate over the interval (default: none)."""
        return None

    @abc.abstractmethod
    def predict(self, belief: Belief, interval: Interval, navigation: Any) -> BlockContext:
        """Propagate ``belief`` to the end of the interval; the context the models read."""

    @abc.abstractmethod
    def correct(
        self, belief: Belief, interval: Interval, context: BlockContext, output: Output
    ) -> None:
        """After the update: correct navigation / advance the pose, write the output track."""

    @abc.abstractmethod
    def output_times(self, inputs: NavInputs, blocks: Sequence[slice]) -> np.ndarray:
        """The time grid of the output pose track."""

    @abc.abstractmethod
    def output_parameters(self, belief: Belief) -> tuple[np.ndarray, np.ndarray]:
        """(K, 10) parameter estimates and (K, 10) variances after the correction."""

    def filter_rows(self, belief: Belief, rows: MeasurementRows) -> MeasurementRows:
        """The models' rows in the filter's own coordinates (default: the same)."""
        return rows

    def output_pose_covariance(self, belief: Belief) -> np.ndarray:
        """(K, 3, 3) covariance of the output pose after the correction."""
        pose = self.layout.group("pose")
        return belief.covariance[:, pose[:, None], pose[None, :]]

    def finish(self, belief: Belief, estimate: Estimate) -> Estimate:
        """Last touches of the Estimate (extra counts); default: unchanged."""
        return estimate

    # ------------------------------------------------------------------ the loop
    def _estimate(self, log: SensorLog) -> Estimate:
        inputs = preintegrate(log)
        belief = self.start(log, inputs)
        gating = self.gating.for_log(log)
        decisions = CompassDecisions.start(gating, log)
        blocks = filter_blocks(inputs, self.filter_settings.rate_hz)
        every = self.filter_settings.record_every
        output_times = self.output_times(inputs, blocks)
        output = Output.allocate(output_times, inputs.runs, every)
        record = Record(inputs.runs, len(blocks), every)
        clock = _Clock()
        with clock("filter"):
            self.plan(belief, inputs, blocks)
        loop = self.compiled_loop(gating) if self.filter_settings.compiled_loop else None
        if loop is not None:
            with clock("filter"):
                healthy, bound_hits = loop(belief, inputs, blocks, decisions, output, record)
        else:
            healthy, bound_hits = self._python_loop(
                belief, inputs, blocks, gating, decisions, output, record, clock
            )
        update_t = inputs.time[np.array([s.stop - 1 for s in blocks], dtype=np.intp)]
        pose, degraded = output.arrays()
        estimate = Estimate(
            scheme=self.name,
            t=output.t,
            pose=pose,
            update_t=update_t if every == 1 else update_t[record.decimation.kept],
            pose_covariance=record.pose_covariance,
            parameters=record.parameters,
            parameter_std=record.parameter_std,
            nis=record.nis,
            nis_dof=record.nis_dof,
            compass_t=decisions.time,
            compass_accepted=decisions.accepted,
            compass_field_ok=decisions.field_ok,
            degraded=degraded,
            counts={
                "filter_updates": int(update_t.size),
                "navigation_steps": int(output_times.size),
                "compass_used": int(decisions.accepted.sum()),
                "parameter_bound_hits": int(bound_hits.sum()),
            },
            timing=clock.seconds,
            flags={"covariance not finite": ~healthy},
            run_counts={"parameter_bound_hits": bound_hits},
        )
        return self.finish(belief, estimate)

    # ------------------------------------------------------------------ the compiled loop
    #: the scheme's compiled loop (``"indirect"``, ``"direct"``, ``"prefilter"``:
    #: :mod:`fusion_arch.schemes.compiled`); None: the scheme has none
    compiled_loop_kind: ClassVar[str | None] = None
    #: the types of the core models that loop computes, in order
    compiled_loop_models: ClassVar[tuple[type, ...]] = ()
    #: (class, method names) the loop writes again: a scheme overriding one runs the Python loop
    compiled_loop_hooks: ClassVar[tuple[tuple[type, tuple[str, ...]], ...]] = ()
    #: the compiled loop propagates the error mean itself (the feed-forward filter's)
    compiled_loop_propagates_error_mean: ClassVar[bool] = False

    def _load(self) -> None:
        """Also load (or compile: ≈ 30 s once per machine, then cached on disk) the compiled
        loop, where it will run."""
        super()._load()
        if self.filter_settings.compiled_loop and self.reproduces_loop():
            from fusion_arch.schemes.compiled import warm_up

            warm_up(self.compiled_loop_kind)

    def reproduces_loop(self) -> bool:
        """The scheme's compiled loop is the Python loop's equal here: it has one, with the
        numpy backend and the sequential update, exactly the core models it computes, no pose
        measurements, no propagated error mean unless the loop propagates it
        (:attr:`compiled_loop_propagates_error_mean`), and none of :attr:`compiled_loop_hooks`
        overridden (:meth:`overrides_none_of`)."""
        return (
            self.compiled_loop_kind is not None
            and self.filter_settings.backend.name == "numpy"
            and self.filter_settings.sequential_update
            and not self.pose_models
            and [type(m) for m in self.core_models] == list(self.compiled_loop_models)
            and (not self.propagates_error_mean or self.compiled_loop_propagates_error_mean)
            and self.overrides_none_of(self.compiled_loop_hooks)
        )

    def compiled_loop(self, gating: CompassGate) -> CompiledLoop | None:
        """The loop below as one compiled call where :meth:`reproduces_loop`, else None;
        ``filter.compiled_loop=false`` never asks. It takes (belief, inputs, blocks, decisions,
        output, record), leaves them as :meth:`_python_loop` would, and returns the same
        (healthy, bound hits)."""
        return functools.partial(self._compiled_run, gating) if self.reproduces_loop() else None

    def _compiled_run(
        self,
        gating: CompassGate,
        belief: Belief,
        inputs: NavInputs,
        blocks: Sequence[slice],
        decisions: CompassDecisions,
        output: Output,
        record: Record,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The compiled loop over the loop's shared arguments
        (:class:`~fusion_arch.schemes.compiled.SharedArguments`): the scheme's own call
        (:meth:`_call_compiled_loop`), then the loop's compass decisions into ``decisions``."""
        from fusion_arch.schemes import compiled as loops  # numba: loaded on first use

        shared = loops.SharedArguments.of(self, gating, inputs, blocks, decisions, output, record)
        healthy, hits = self._call_compiled_loop(loops, shared, belief)
        shared.finish(decisions)
        return healthy, hits

    def _call_compiled_loop(
        self, loops: ModuleType, shared: SharedArguments, belief: Belief
    ) -> tuple[np.ndarray, np.ndarray]:
        """The call of the scheme's compiled loop in ``loops`` (:mod:`fusion_arch.schemes.
        compiled`) with the ``shared`` arguments and its own figures, ``belief`` updated in
        place; returns (K,) healthy and (K,) bound hits. A scheme with a
        :attr:`compiled_loop_kind` implements it."""
        raise NotImplementedError(f"{type(self).__name__} has no compiled loop")

    def overrides_none_of(self, hooks: Sequence[tuple[type, Sequence[str]]]) -> bool:
        """None of the (class, method names) ``hooks`` is overridden by this scheme's class:
        what a compiled loop, which writes those methods again, checks before it stands in
        for the Python loop."""
        kind = type(self)
        return all(getattr(kind, h) is getattr(owner, h) for owner, names in hooks for h in names)

    def _python_loop(
        self,
        belief: Belief,
        inputs: NavInputs,
        blocks: Sequence[slice],
        gating: CompassGate,
        decisions: CompassDecisions,
        output: Output,
        record: Record,
        clock: _Clock,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Steps 1–6 of the module docstring for every interval; returns (K,) healthy (the
        belief stayed finite) and (K,) the parameter bound hits."""
        healthy = np.ones(inputs.runs, dtype=bool)
        gauss_markov = self._gauss_markov_columns()
        bounded = self._bounded_columns()
        bound_hits = np.zeros(inputs.runs, dtype=np.int64)
        for m, steps in enumerate(blocks):
            compass_samples = inputs.compass_samples(steps.start, steps.stop)
            interval = Interval(m, steps, inputs.block(steps.start, steps.stop, compass_samples))
            with clock("navigation"):
                navigation = self.navigate(belief, interval)
            with clock("filter"):
                if gauss_markov:
                    self._gauss_markov_step(belief, interval, gauss_markov)
                context = self.predict(belief, interval, navigation)
                rows = MeasurementRows.stack(
                    [mm.measure(context) for mm in self.measurement_models]
                )
                rows = self.filter_rows(belief, rows)
                rows = gate_compass_rows(
                    rows,
                    belief.covariance,
                    decisions,
                    compass_samples,
                    gating,
                )
                result = self._update(belief, rows)
                belief.mean, belief.covariance = result.mean, result.covariance
                healthy &= _finite_belief(belief)
                if bounded is not None:
                    bound_hits += self._project_parameters(belief, *bounded)
                self.correct(belief, interval, context, output)
                if record.keeps(m):
                    parameters, variances = self.output_parameters(belief)
                    record.record(
                        m,
                        self.output_pose_covariance(belief),
                        parameters,
                        variances,
                        result.nis,
                        rows.valid.sum(axis=1),
                    )
        return healthy, bound_hits

    def _parameter_column(self, name: str) -> int | None:
        """State column of a sensor parameter (``name`` in a total state, ``d<name>`` in an
        error state), None if the state does not hold it."""
        for state_name in (name, f"d{name}"):
            if self.layout.has(state_name):
                return int(self.layout.indices((state_name,))[0])
        return None

    def _gauss_markov_columns(self) -> list[tuple[int, int, float, float, float]]:
        """(parameter index, state column, q, T, prior mean μ) of the tuning's Gauss–Markov
        parameters the state holds."""
        prior = self.tuning.prior_mean(1)[0]
        out = []
        for name, (q, correlation_s) in self.tuning.gauss_markov().items():
            column = self._parameter_column(name)
            if column is not None:
                index = PARAMETER_NAMES.index(name)
                out.append((index, column, q, correlation_s, float(prior[index])))
        return out

    def _nominal_parameters(self, belief: Belief) -> np.ndarray | None:
        """(K, 10) the nominal parameters an indirect scheme's error state is added to (its
        total parameter estimate is nominal + error); None in a direct scheme, whose state holds
        the total estimate itself."""
        return belief.extra.get("parameters") if self.kind == "indirect" else None

    def _bounded_columns(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(parameter indices, state columns) of the bounded parameters the state holds; None
        if there are none. Raises SchemeError if the tuning's prior mean of one lies outside its
        bound (the projection would otherwise move it at the first update)."""
        bounds = self.filter_settings.parameter_bounds
        prior = self.tuning.prior_mean(1)[0]
        indices, columns = [], []
        for index, name in enumerate(PARAMETER_NAMES):
            column = self._parameter_column(name)
            low, high = bounds.interval(name)
            if column is None or (low == -np.inf and high == np.inf):
                continue
            if not low <= prior[index] <= high:
                raise SchemeError(
                    f"the tuning's prior mean of {name}, {prior[index]:.6g}, lies outside"
                    f" filter.parameter_bounds.{name} [{low:g}, {high:g}]; allowed: a prior"
                    f" inside the bound, or filter.parameter_bounds.{name}=[low,high] around it"
                )
            indices.append(index)
            columns.append(column)
        if not indices:
            return None
        return np.array(indices, dtype=np.intp), np.array(columns, dtype=np.intp)

    def _project_parameters(
        self, belief: Belief, indices: np.ndarray, columns: np.ndarray
    ) -> np.ndarray:
        """Clip the parameter estimates onto ``filter.parameter_bounds``
        (:mod:`fusion_arch.nav.parameter_bounds`: estimate projection, covariance unchanged); the
        estimate is the state itself in a direct filter, the nominal parameters plus the error
        state in an indirect one. Returns (K,) the number of clipped parameters per run."""
        bounds = self.filter_settings.parameter_bounds
        nominal = self._nominal_parameters(belief)
        offset = 0.0 if nominal is None else nominal[:, indices]
        values = belief.mean[:, columns] + offset
        outside = bounds.outside(values, indices)
        if not outside.any():
            return np.zeros(values.shape[0], dtype=np.int64)
        mean = belief.mean.copy()
        mean[:, columns] = np.where(
            outside, bounds.project(values, indices) - offset, mean[:, columns]
        )
        belief.mean = mean
        return np.count_nonzero(outside, axis=1).astype(np.int64)

    def _gauss_markov_step(
        self,
        belief: Belief,
        interval: Interval,
        columns: list[tuple[int, int, float, float, float]],
    ) -> None:
        """Decay of each Gauss–Markov parameter over the interval (Tuning docstring): the total
        estimate reverts to the prior mean μ — in the state of a direct filter, in the nominal
        parameters of an indirect one (whose error mean decays by the same factor) — and the
        covariance's row and column scale by a = e^(−Δ/T), plus q²·T/2·(1 − a²) on the diagonal."""
        duration = float(np.sum(interval.block.dt))
        mean, covariance = belief.mean.copy(), belief.covariance.copy()
        nominal = self._nominal_parameters(belief)
        if nominal is not None:
            nominal = nominal.copy()
        for index, column, q, correlation_s, prior in columns:
            a = float(np.exp(-duration / correlation_s))
            # q²·T/2·(1 − a²) with 1 − a² = −expm1(−2Δ/T): exact also for T ≫ Δ (→ q²·Δ)
            added = q * q * correlation_s / 2.0 * -np.expm1(-2.0 * duration / correlation_s)
            if nominal is None:
                mean[:, column] = prior + (mean[:, column] - prior) * a
            else:
                mean[:, column] *= a
                nominal[:, index] = prior + (nominal[:, index] - prior) * a
            covariance[:, column, :] *= a
            covariance[:, :, column] *= a
            covariance[:, column, column] += added
        belief.mean, belief.covariance = mean, covariance
        if nominal is not None:
            belief.extra["parameters"] = nominal

    def _update(self, belief: Belief, rows: MeasurementRows) -> UpdateResult:
        backend = self.filter_settings.backend
        if self.filter_settings.sequential_update:
            return backend.update_rows(
                belief.mean,
                belief.covariance,
                rows.innovation,
                rows.jacobian,
                rows.noise_variances(),
            )
        return backend.update(
            belief.mean,
            belief.covariance,
            rows.innovation,
            rows.jacobian,
            rows.noise_covariance(),
            predicted_measurement=np.zeros_like(rows.innovation),
        )


class IntervalMeansPlan:
    """For the direct schemes (mixed in before :class:`FilteringScheme`): :meth:`plan` computes
    the interval means of the raw readings of every filter interval in one vectorised pass
    (:func:`~fusion_arch.nav.direct_model.aggregate_intervals`), :meth:`interval_readings` hands
    one interval's :class:`~fusion_arch.nav.direct_model.AggregatedReadings` to ``predict``."""

    def plan(self, belief: Belief, inputs: NavInputs, blocks: Sequence[slice]) -> None:
        belief.extra["interval_means"] = aggregate_intervals(inputs, blocks)

    @staticmethod
    def interval_readings(belief: Belief, interval: Interval) -> AggregatedReadings:
        return belief.extra["interval_means"].readings(interval.index, interval.block)


def _finite_belief(belief: Belief, compiled: bool = True) -> np.ndarray:
    """(K,) the mean is finite and the covariance finite with non-negative variances (to
    −1e-12). ``compiled``: one numba loop (:func:`fusion_arch.filters.compiled.finite_beliefs`);
    else the numpy expression below, its reference (``tests/schemes/test_scheme_loop.py``)."""
    if compiled:
        from fusion_arch.filters.compiled import finite_beliefs, rows_arguments

        return finite_beliefs(*rows_arguments(belief.mean, belief.covariance), 1e-12)
    variances = np.diagonal(belief.covariance, axis1=1, axis2=2)
    finite = np.all(np.isfinite(belief.mean), axis=1) & np.all(np.isfinite(variances), axis=1)
    return finite & np.all(variances >= -1e-12, axis=1)


class _Clock:
    """Wall seconds per named phase."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {"navigation": 0.0, "filter": 0.0}

    @contextmanager
    def __call__(self, phase: str) -> Iterator[None]:
        started = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[phase] = self.seconds.get(phase, 0.0) + time.perf_counter() - started
