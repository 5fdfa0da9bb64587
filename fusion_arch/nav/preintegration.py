"""Pre-integration of the raw sensor streams on the navigation grid (done once per log).

**Navigation grid.** The navigation equations run at sensor rate on the encoder timetable: nav step
j covers the latency-corrected interval (τ_{j−1}, τ_j] of encoder sample j, τ_j = t_j − latency,
τ_j − τ_{j−1} = Δ_j from :func:`fusion_arch.log.sample_intervals`. A gap in the timetable (an
outage that all runs share) leaves a hole between two sample intervals; it is filled with steps of
about one nominal period on which the encoders are unavailable, so the grid is contiguous. A log
without encoders uses the gyro timetable the same way (encoders unavailable everywhere).

**Linearity in the parameters.** Every corrected reading is ``(1 + s)·raw + b`` (docs/architecture.md §3), so
every sensor integral over a nav step is a linear function of the parameters of *raw* integrals:
``∫ corrected dt = (1 + s)·∫ raw dt + b·Δt``. The raw integrals are computed here once, and the
navigation equations (:mod:`fusion_arch.nav.navigation`) apply any parameter vector to them.

**Interval sensors, no resampling.** A gyro or accelerometer sample k is the mean of the rate over
its own interval (s_k, e_k] = (t_k − latency − Δ_k, t_k − latency]. The raw rate is taken as
piecewise constant, equal to the sample mean on its interval, and zero-measure nowhere else; its
cumulative integral C(t) is exact at every sample boundary and linear in between, and the integral
over a nav step is C(τ_j) − C(τ_{j−1}). This is exact (no interpolation or resampling error) for
every nav step that covers whole sensor samples, and for any step whenever the true rate is
constant within each sensor sample; otherwise the only error is the within-sample variation of the
rate on the partial sample at each end of the step.

**Availability.** A step's gyro (accelerometer) is unavailable in run k if any sample overlapping
the step by more than :data:`TIME_TOLERANCE_S` is NaN in that run (dropout), or if part of the step
is not covered by any sample (outage); the encoders are unavailable on filler steps and where the
encoder sample is NaN. Unavailable entries hold 0.0; the masks are authoritative.

Compass samples (instants) are kept with their latency-corrected times and the index of the nav
step containing each one.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from fusion_arch.log import SensorLog, Stream, sample_intervals

#: Overlaps and coverage holes shorter than this [s] are ignored (floating-point rounding).
TIME_TOLERANCE_S = 1e-9


@dataclass(frozen=True)
class InstantSamples:
    """Samples of an instantaneous stream on the grid: latency-corrected ``time`` (C,),
    ``values`` (K, C, d) (NaN where a run lost the sample) and ``step`` (C,) the nav step
    holding each sample (−1: off the grid)."""

    time: np.ndarray
    values: np.ndarray
    step: np.ndarray

    def inside(self, start: int, stop: int) -> InstantSamples:
        keep = (self.step >= start) & (self.step < stop)
        return InstantSamples(self.time[keep], self.values[:, keep], self.step[keep] - start)

    def select_runs(self, runs: np.ndarray) -> InstantSamples:
        return replace(self, values=self.values[runs])


#: Streams NavInputs holds in fields of their own (other instantaneous streams go to ``instants``).
_DEDICATED_STREAMS = ("encoders", "gyro", "accelerometer", "compass", "magnetometer")


#: per-object caches of NavInputs (in its ``__dict__``, beside the frozen fields)
_CACHES = ("_compass_order", "_availability")


@dataclass(frozen=True)
class NavInputs:
    """Raw sensor integrals on the navigation grid: (J,) time arrays and (K, J) run arrays.

    * ``time`` (J,): end τ_j of nav step j [s], latency-corrected sensor time; ``dt`` (J,) its
      length, so step j covers (time[j] − dt[j], time[j]].
    * ``encoder_left``, ``encoder_right`` (K, J): raw mean wheel speeds over the step [m/s].
    * ``gyro_integral`` (K, J): ∫ raw gyro rate dt over the step [rad].
    * ``accel_x_integral``, ``accel_y_integral`` (K, J): ∫ raw body specific force dt [m/s].
    * ``encoder_available``, ``gyro_available``, ``accel_available`` (K, J) bool.
    * ``nominal_track_width_m``: b_nominal [m] the log declares.
    * ``compass_time`` (C,) latency-corrected sample times [s], ``compass_heading`` (K, C) raw
      headings [rad] (NaN: dropout), ``compass_step`` (C,) index of the nav step whose interval
      contains the sample time (relative to this object; −1 if outside the grid).
    * ``grid_source``: the stream whose timetable defines the grid ("encoders" or "gyro").
    """

    time: np.ndarray
    dt: np.ndarray
    encoder_left: np.ndarray
    encoder_right: np.ndarray
    gyro_integral: np.ndarray
    accel_x_integral: np.ndarray
    accel_y_integral: np.ndarray
    encoder_available: np.ndarray
    gyro_available: np.ndarray
    accel_available: np.ndarray
    nominal_track_width_m: float
    compass_time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    compass_heading: np.ndarray = field(default_factory=lambda: np.zeros((1, 0)))
    compass_step: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    grid_source: str = "encoders"
    instants: Mapping[str, InstantSamples] = field(default_factory=dict)

    _RUN_FIELDS = (
        "encoder_left",
        "encoder_right",
        "gyro_integral",
        "accel_x_integral",
        "accel_y_integral",
        "encoder_available",
        "gyro_available",
        "accel_available",
    )

    def __post_init__(self) -> None:
        steps = np.shape(self.time)
        if len(steps) != 1 or np.shape(self.dt) != steps:
            raise ValueError(
                f"NavInputs: time and dt must be (J,) arrays, got {steps}, {np.shape(self.dt)}"
            )
        if not np.all(np.asarray(self.dt) > 0):
            raise ValueError("NavInputs: every nav step length dt must be positive")
        runs = np.shape(self.encoder_left)[0] if np.ndim(self.encoder_left) == 2 else -1
        for name in self._RUN_FIELDS:
            if np.shape(getattr(self, name)) != (runs, steps[0]):
                raise ValueError(
                    f"NavInputs.{name}: expected shape (K, J) = ({runs}, {steps[0]}), "
                    f"got {np.shape(getattr(self, name))}"
                )
        count = np.shape(self.compass_time)[0]
        if count == 0 and np.shape(self.compass_heading) != (runs, 0):
            object.__setattr__(self, "compass_heading", np.zeros((runs, 0)))
        if np.shape(self.compass_heading) != (runs, count) or np.shape(self.compass_step) != (
            count,
        ):
            raise ValueError(
                f"NavInputs: compass_heading must be (K, C) = ({runs}, {count}) and compass_step"
                f" (C,), got {np.shape(self.compass_heading)}, {np.shape(self.compass_step)}"
            )

    @property
    def runs(self) -> int:
        """K, the number of Monte Carlo runs."""
        return int(self.encoder_left.shape[0])

    @property
    def steps(self) -> int:
        """J, the number of nav steps."""
        return int(self.time.shape[0])

    @property
    def start_time(self) -> float:
        """Start of the first step [s]: the time of the initial navigation state."""
        return float(self.time[0] - self.dt[0])

    @property
    def end_time(self) -> float:
        return float(self.time[-1])

    @property
    def time_start(self) -> np.ndarray:
        """(J,) start τ_{j−1} of each step."""
        return self.time - self.dt

    @property
    def compass_available(self) -> np.ndarray:
        """(K, C) bool: the compass sample exists in that run and lies on the grid."""
        return np.isfinite(self.compass_heading) & (self.compass_step >= 0)[None, :]

    def block(self, start: int, stop: int, compass_samples: np.ndarray | None = None) -> NavInputs:
        """The steps ``start:stop`` (and the compass samples inside them, re-indexed);
        ``compass_samples``: their :meth:`compass_samples`, if the caller has them already."""
        if not 0 <= start < stop <= self.steps:
            raise ValueError(
                f"nav block [{start}, {stop}) must be a non-empty range inside [0, {self.steps})"
            )
        s = slice(start, stop)
        inside = self.compass_samples(start, stop) if compass_samples is None else compass_samples
        return self.unchecked_copy(
            time=self.time[s],
            dt=self.dt[s],
            encoder_left=self.encoder_left[:, s],
            encoder_right=self.encoder_right[:, s],
            gyro_integral=self.gyro_integral[:, s],
            accel_x_integral=self.accel_x_integral[:, s],
            accel_y_integral=self.accel_y_integral[:, s],
            encoder_available=self.encoder_available[:, s],
            gyro_available=self.gyro_available[:, s],
            accel_available=self.accel_available[:, s],
            compass_time=self.compass_time[inside],
            compass_heading=self.compass_heading[:, inside],
            compass_step=self.compass_step[inside] - start,
            instants={n: s.inside(start, stop) for n, s in self.instants.items()},
        )

    def raw_integrals(self) -> np.ndarray:
        """(K, J, 5) float64 (r_L, r_R, G, ∫a_x, ∫a_y) of every step, C-contiguous (what the
        compiled kernels of :mod:`fusion_arch.nav.compiled` take)."""
        return np.ascontiguousarray(
            np.stack(
                [
                    self.encoder_left,
                    self.encoder_right,
                    self.gyro_integral,
                    self.accel_x_integral,
                    self.accel_y_integral,
                ],
                axis=-1,
            ),
            dtype=np.float64,
        )

    def availability(self) -> np.ndarray:
        """(K, J, 3) bool (encoders, gyro, accelerometer) of every step, C-contiguous; formed
        once per NavInputs (the navigation and two models of an update each ask for it), so
        it must not be written to."""
        cached = self.__dict__.get("_availability")
        if cached is None:
            cached = np.ascontiguousarray(
                np.stack(
                    [self.encoder_available, self.gyro_available, self.accel_available], axis=-1
                ),
                dtype=np.bool_,
            )
            self.__dict__["_availability"] = cached  # a cache: the fields are not changed
        return cached

    def compass_samples(self, start: int, stop: int) -> np.ndarray:
        """Ascending indices of the compass samples on the steps ``start:stop`` (those of
        ``compass_step`` in [start, stop)): two binary searches in the samples sorted by step
        (sorted once per NavInputs), not a scan of every sample of the log per block."""
        order = self.__dict__.get("_compass_order")
        if order is None:
            on_grid = np.flatnonzero(self.compass_step >= 0)
            ranked = on_grid[np.argsort(self.compass_step[on_grid], kind="stable")]
            order = (ranked, self.compass_step[ranked])
            self.__dict__["_compass_order"] = order  # a cache: the fields are not changed
        ranked, steps = order
        low, high = np.searchsorted(steps, (start, stop), side="left")
        return np.sort(ranked[low:high])

    def unchecked_copy(self, **changes: Any) -> NavInputs:
        """A copy with ``changes``, without ``__post_init__``'s checks: only for changes that keep
        the shapes consistent by construction (slices along J of every field, as in
        :meth:`block`, or arrays of the same shapes). The checks cost more than the slicing, and
        this runs several times per filter update."""
        new = object.__new__(NavInputs)
        new.__dict__.update(self.__dict__)
        for cache in _CACHES:  # compass_samples' and availability's are the original's
            new.__dict__.pop(cache, None)
        new.__dict__.update(changes)
        return new

    def step(self, j: int) -> NavInputs:
        """The single step j as a one-step :class:`NavInputs`."""
        return self.block(j, j + 1)

    def select_runs(self, runs: np.ndarray) -> NavInputs:
        """The runs ``runs`` (indices along K)."""
        r = np.asarray(runs, dtype=np.intp)
        return replace(
            self,
            encoder_left=self.encoder_left[r],
            encoder_right=self.encoder_right[r],
            gyro_integral=self.gyro_integral[r],
            accel_x_integral=self.accel_x_integral[r],
            accel_y_integral=self.accel_y_integral[r],
            encoder_available=self.encoder_available[r],
            gyro_available=self.gyro_available[r],
            accel_available=self.accel_available[r],
            compass_heading=self.compass_heading[r],
            instants={n: s.select_runs(r) for n, s in self.instants.items()},
        )

    def stream_samples(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(time (C,), values (K, C, d)) of an instantaneous stream's samples on these steps
        (C = 0 if the log has no such stream)."""
        samples = self.instants.get(name)
        if samples is None:
            return np.zeros(0), np.zeros((self.runs, 0, 0))
        return samples.time, samples.values


@dataclass(frozen=True)
class _IntervalSamples:
    """An interval stream: sample k covers (start[k], end[k]]; values (K, N, d) with NaN→0."""

    start: np.ndarray
    end: np.ndarray
    values: np.ndarray
    valid: np.ndarray
    period: float


def _stream_rate(stream: Stream, name: str) -> float:
    rate = stream.attrs.get("rate_hz")
    if rate is None:
        if stream.t.size < 2:
            raise ValueError(
                f"stream {name!r}: attrs['rate_hz'] is missing and cannot be estimated"
            )
        rate = 1.0 / float(np.median(np.diff(stream.t)))
    rate = float(rate)
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"stream {name!r}: rate_hz must be a positive number, got {rate!r}")
    return rate


def _latency(stream: Stream) -> float:
    return float(stream.attrs.get("latency_s", 0.0))


def _interval_samples(stream: Stream, name: str) -> _IntervalSamples:
    rate = _stream_rate(stream, name)
    t = np.asarray(stream.t, dtype=np.float64)
    end = t - _latency(stream)
    delta = sample_intervals(t, rate)
    start = end - delta
    if t.size > 1:
        contiguous = np.diff(t) <= 1.5 / rate
        start[1:] = np.where(contiguous, end[:-1], start[1:])
    values = np.asarray(stream.values, dtype=np.float64)
    valid = np.all(np.isfinite(values), axis=-1)
    return _IntervalSamples(
        start=start,
        end=end,
        values=np.where(np.isfinite(values), values, 0.0),
        valid=valid,
        period=1.0 / rate,
    )


def _nav_grid(samples: _IntervalSamples) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time_end, dt, sample_index) of the contiguous grid; sample_index −1 on hole fillers."""
    ends: list[np.ndarray] = []
    index: list[np.ndarray] = []
    n = samples.end.size
    holes = np.flatnonzero(samples.start[1:] > samples.end[:-1] + TIME_TOLERANCE_S) + 1
    first = 0
    for k in [*holes.tolist(), n]:
        ends.append(samples.end[first:k])
        index.append(np.arange(first, k))
        if k < n:
            a, b = samples.end[k - 1], samples.start[k]
            m = max(1, round((b - a) / samples.period))
            fill = a + (b - a) * np.arange(1, m + 1) / m
            fill[-1] = b
            ends.append(fill)
            index.append(np.full(m, -1))
        first = k
    time = np.concatenate(ends)
    sample_index = np.concatenate(index).astype(np.intp)
    dt = np.empty_like(time)
    dt[0] = samples.end[0] - samples.start[0]
    dt[1:] = np.diff(time)
    return time, dt, sample_index


def _cumulative(
    samples: _IntervalSamples, rate: np.ndarray, t: np.ndarray, k: np.ndarray | None = None
) -> np.ndarray:
    """∫_{−∞}^{t} of the piecewise-constant ``rate`` (..., N) at times t (Q,) → (..., Q);
    ``k``: ``searchsorted(samples.end, t, side="right")``, if the caller has it already."""
    lengths = samples.end - samples.start
    total = np.zeros((*rate.shape[:-1], rate.shape[-1] + 1))
    total[..., 1:] = np.cumsum(rate * lengths, axis=-1)
    if k is None:
        k = np.searchsorted(samples.end, t, side="right")
    inside = k < samples.end.size
    kk = np.minimum(k, samples.end.size - 1)
    partial = np.where(inside, np.clip(t - samples.start[kk], 0.0, None), 0.0)
    return total[..., k] + rate[..., kk] * partial


def _integrate(
    samples: _IntervalSamples, t_start: np.ndarray, t_end: np.ndarray, compiled: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Raw integrals (K, J, d) over (t_start, t_end] and availability (K, J).

    ``compiled``: one merge pass over samples and steps
    (:func:`fusion_arch.nav.compiled.interval_integrals`, ≈ 0.1× this route's time on a 100 Hz
    log); else differences of cumulative sums, the numpy reference below (both equal brute force,
    ``tests/nav/test_nav_preintegration.py``)."""
    if compiled:
        from fusion_arch.jit import contiguous
        from fusion_arch.nav.compiled import interval_integrals  # numba: loaded on first use

        return interval_integrals(
            contiguous(samples.start),
            contiguous(samples.end),
            contiguous(samples.values),
            contiguous(samples.valid, np.bool_),
            contiguous(t_start),
            contiguous(t_end),
            TIME_TOLERANCE_S,
        )
    values = np.moveaxis(samples.values, -1, 0)  # (d, K, N)
    k_end = np.searchsorted(samples.end, t_end, side="right")
    k_start = np.searchsorted(samples.end, t_start, side="right")
    integral = _cumulative(samples, values, t_end, k_end) - _cumulative(
        samples, values, t_start, k_start
    )
    ones = np.ones(samples.end.size)
    covered = _cumulative(samples, ones, t_end, k_end) - _cumulative(
        samples, ones, t_start, k_start
    )
    full = covered >= (t_end - t_start) - TIME_TOLERANCE_S
    first = np.searchsorted(samples.end, t_start + TIME_TOLERANCE_S, side="right")
    stop = np.maximum(np.searchsorted(samples.start, t_end - TIME_TOLERANCE_S, side="left"), first)
    invalid = np.zeros((samples.valid.shape[0], samples.valid.shape[1] + 1), dtype=np.int64)
    invalid[:, 1:] = np.cumsum(~samples.valid, axis=1)
    clean = (invalid[:, stop] - invalid[:, first]) == 0
    available = clean & full[None, :]
    integral = np.where(available[None], integral, 0.0)
    return np.moveaxis(integral, 0, -1), available


def preintegrate(log: SensorLog, compiled: bool = True) -> NavInputs:
    """Raw integrals of every interval sensor of ``log`` on its navigation grid (see module doc);
    ``compiled``: the integrals by the numba merge pass, else by the numpy route (``_integrate``)."""
    if log.has("encoders"):
        grid_source = "encoders"
    elif log.has("gyro"):
        grid_source = "gyro"
    else:
        raise ValueError(
            "pre-integration needs an 'encoders' or a 'gyro' stream to define the grid"
        )
    runs = log.runs
    grid_samples = _interval_samples(log.streams[grid_source], grid_source)
    time, dt, sample_index = _nav_grid(grid_samples)
    t_start = time - dt
    steps = time.size

    enc = np.zeros((runs, steps, 2))
    enc_ok = np.zeros((runs, steps), dtype=bool)
    if grid_source == "encoders":
        on_sample = sample_index >= 0
        idx = sample_index[on_sample]
        enc[:, on_sample] = grid_samples.values[:, idx]
        enc_ok[:, on_sample] = grid_samples.valid[:, idx]
        enc = np.where(enc_ok[..., None], enc, 0.0)

    def integrate(name: str, columns: int) -> tuple[np.ndarray, np.ndarray]:
        if not log.has(name):
            return np.zeros((runs, steps, columns)), np.zeros((runs, steps), dtype=bool)
        return _integrate(_interval_samples(log.streams[name], name), t_start, time, compiled)

    gyro, gyro_ok = integrate("gyro", 1)
    accel, accel_ok = integrate("accelerometer", 2)

    compass_time = np.zeros(0)
    compass_heading = np.zeros((runs, 0))
    if log.has("compass"):
        stream = log.streams["compass"]
        compass_time = np.asarray(stream.t, dtype=np.float64) - _latency(stream)
        compass_heading = np.asarray(stream.values, dtype=np.float64)[..., 0]
    compass_step = _grid_steps(time, t_start, compass_time)
    instants = {
        name: InstantSamples(
            np.asarray(stream.t, dtype=np.float64) - _latency(stream),
            np.asarray(stream.values, dtype=np.float64),
            _grid_steps(time, t_start, np.asarray(stream.t, dtype=np.float64) - _latency(stream)),
        )
        for name, stream in log.streams.items()
        if stream.attrs.get("averaging") == "instant" and name not in _DEDICATED_STREAMS
    }

    return NavInputs(
        time=time,
        dt=dt,
        encoder_left=enc[..., 0],
        encoder_right=enc[..., 1],
        gyro_integral=gyro[..., 0],
        accel_x_integral=accel[..., 0],
        accel_y_integral=accel[..., 1],
        encoder_available=enc_ok,
        gyro_available=gyro_ok,
        accel_available=accel_ok,
        nominal_track_width_m=float(log.nominal_track_width_m),
        compass_time=compass_time,
        compass_heading=compass_heading,
        compass_step=compass_step,
        grid_source=grid_source,
        instants=instants,
    )


def _grid_steps(time: np.ndarray, t_start: np.ndarray, instants: np.ndarray) -> np.ndarray:
    """(C,) index of the nav step (τ_{j−1}, τ_j] holding each instant; −1 off the grid."""
    step = np.searchsorted(time, instants, side="left")
    on_grid = (instants > t_start[0]) & (step < time.size)
    return np.where(on_grid, step, -1).astype(np.intp)


def filter_blocks(inputs: NavInputs, rate_hz: float) -> list[slice]:
    """Nav-step slices of the filter intervals at ``rate_hz``: block n holds the steps whose end
    time lies in (t0 + (n−1)/f, t0 + n/f], t0 = ``inputs.start_time``; empty intervals (filter
    faster than the grid) are skipped, so each block ends on a nav step (the filter update time)."""
    rate = float(rate_hz)
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"filter rate must be a positive number of Hz, got {rate_hz!r}")
    epoch = np.ceil((inputs.time - inputs.start_time) * rate - 1e-9).astype(np.int64)
    cuts = np.flatnonzero(np.diff(epoch)) + 1
    bounds = [0, *cuts.tolist(), inputs.steps]
    return [slice(a, b) for a, b in itertools.pairwise(bounds)]
