"""The compare job's data path, in memory-bounded chunks of Monte Carlo runs.

scenario → truth (once) → per chunk of runs: sensors → SensorLog → faults → plausibility →
scheme → Estimate → metrics → rows. The rows of every chunk are concatenated in run order; the
table equals the one-batch table (run r of a chunk is run r of the batch, bit for bit). Chunk
sizes come from :class:`fusion_arch.memory.ChunkPlanner`.

Simulations are reused within a process: a job whose runs fit in one chunk keeps its prepared
log (after faults and plausibility) under its ``simulation_key`` — the scenario, sensor grade,
faults, plausibility check, seed and runs that determine it — and the next job of the same key in
that process (a sweep's worker running scheme after scheme on one scenario) takes it instead of
simulating again; one entry, cleared before a different simulation is made and dropped by a job
that will not reuse it (one run in chunks, runs identified one by one, a recorded log, another
task), so memory stays that of one job. The kept arrays are read-only, so a scheme writing into
its input fails loudly instead of corrupting the next job's data.

Cost columns (the metric registry's ``cost`` group): the scheme call of every chunk is timed with
``time.process_time`` — the estimate's own CPU time, never a second run of the scheme.
``cpu_s_per_sim_s`` (the on-robot cost of one run) is that time per simulated second in a job of
one run (K = 1), NaN when K > 1; ``batch_cpu_s_per_sim_s`` is the job's total scheme time per run
per simulated second, the cost of the batched study.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fusion_arch.estimate import Estimate
from fusion_arch.faults import FaultInjection
from fusion_arch.log import STREAM_COLUMNS, SensorLog, Truth
from fusion_arch.memory import (
    ChunkPlanner,
    current_rss_bytes,
    estimated_bytes_per_run,
    peak_rss_bytes,
    reset_peak_rss,
)
from fusion_arch.metrics import compute_metrics, pose_nees, scheme_flops
from fusion_arch.metrics.reference import score_against_reference
from fusion_arch.metrics.reference_series import reference_series
from fusion_arch.metrics.registry import PLAUSIBILITY_METRICS
from fusion_arch.metrics.series import SeriesMerger
from fusion_arch.plausibility import PlausibilityCheck
from fusion_arch.results import export_tum, results_table
from fusion_arch.scenarios.base import Scenario
from fusion_arch.schemes.base import Scheme
from fusion_arch.sensors.base import SensorSuite
from fusion_arch.simulation import simulate

__all__ = [
    "ChunkedRuns",
    "JobOutput",
    "clear_simulation_cache",
    "compare_log",
    "compare_simulated",
]

log_ = logging.getLogger("fusion_arch")


@dataclass
class JobOutput:
    """What the compare job produced."""

    table: pd.DataFrame
    series: dict[str, np.ndarray] | None
    #: the estimate and log when the job ran in one chunk (else None: they were not kept)
    estimate: Estimate | None
    log: SensorLog | None
    timings: dict[str, float]
    memory: dict[str, Any]
    notes: list[str] = field(default_factory=list)
    tum_files: list[Path] = field(default_factory=list)
    #: how the estimate was aligned to a recorded log's reference (meta.json "alignment")
    alignment: dict[str, Any] = field(default_factory=dict)


@dataclass
class _Accumulator:
    keys: dict[str, Any]
    rate_hz: float
    tum_dir: Path | None
    align: str = "auto"
    #: a simulation scored against its truth ("truth") or its reference sensor ("reference")
    against: str = "truth"
    alignment: dict[str, Any] = field(default_factory=dict)
    reference_series: dict[str, np.ndarray] | None = None
    tables: list[pd.DataFrame] = field(default_factory=list)
    series: SeriesMerger | None = None
    scheme_cpu_s: float = 0.0
    scheme_wall_s: float = 0.0
    metrics_s: float = 0.0
    duration_s: float = math.nan
    flops: float = math.nan
    notes: list[str] = field(default_factory=list)
    tum_files: list[Path] = field(default_factory=list)
    last: tuple[SensorLog, Estimate] | None = None
    chunks: int = 0


def _modelled_flops(estimate: Estimate, log: SensorLog, rate_hz: float) -> float:
    """The cost model's flops per simulated second, from the scheme's declared sizes."""
    return float(scheme_flops(estimate, log, rate_hz))


def _prepared(
    log: SensorLog, faults: FaultInjection, plausibility: PlausibilityCheck
) -> tuple[SensorLog, dict[str, Any]]:
    """The log a scheme sees: faults injected, implausible samples removed (and their counts)."""
    return plausibility.apply(faults.apply(log))


@dataclass
class _SimulationCache:
    """One prepared simulation (truth, log, removed counts) kept under its key (module doc)."""

    key: str | None = None
    truth: Truth | None = None
    prepared: tuple[SensorLog, dict[str, Any]] | None = None

    def truth_for(self, key: str | None, scenario: Scenario) -> Truth:
        if key is not None and key == self.key and self.truth is not None:
            return self.truth
        self.clear()
        truth = scenario.generate_truth()
        if key is not None:
            self.key, self.truth = key, truth
        return truth

    def clear(self) -> None:
        self.key, self.truth, self.prepared = None, None, None

    def store(self, key: str, prepared: tuple[SensorLog, dict[str, Any]]) -> None:
        _read_only(*prepared)
        self.prepared = prepared if key == self.key else None


def _read_only(log: SensorLog, removed: dict[str, Any]) -> None:
    """Freeze every array a kept simulation holds, so that no consumer can change it."""
    values: list[Any] = [log.initial_pose, *removed.values()]
    values += [a for stream in log.streams.values() for a in (stream.t, stream.values)]
    for part in (log.truth, log.reference):
        if part is not None:
            values += list(vars(part).values())
    while values:
        value = values.pop()
        if isinstance(value, np.ndarray):
            value.flags.writeable = False
        elif isinstance(value, dict):
            values += list(value.values())


_SIMULATIONS = _SimulationCache()


def clear_simulation_cache() -> None:
    """Forget the simulation kept for the next job of the same key (module doc)."""
    _SIMULATIONS.clear()


def _estimate_chunk(
    acc: _Accumulator, log: SensorLog, removed: dict[str, Any], scheme: Scheme
) -> None:
    scheme.prepare()
    cpu0, wall0 = time.process_time(), time.perf_counter()
    estimate = scheme.run(log)
    acc.scheme_cpu_s += time.process_time() - cpu0
    acc.scheme_wall_s += time.perf_counter() - wall0
    started = time.perf_counter()
    # the pose NEES (an eigen-decomposition per update and run) serves the table and the series
    nees = pose_nees(log, estimate)[1] if log.truth is not None else None
    if log.truth is not None and acc.against == "truth":
        metrics = compute_metrics(log, estimate, nees)
        acc.alignment = {
            "requested": acc.align,
            "method": "none",
            "reference_frame": "simulated truth",
        }
    else:
        scores = score_against_reference(log, estimate, acc.align)
        metrics = scores.table
        acc.alignment = scores.meta()
        if log.truth is None:  # a simulation keeps its truth series for the report
            acc.reference_series = reference_series(log, estimate, scores)
    metrics["parameter_bound_hits"] = np.asarray(
        estimate.run_counts.get("parameter_bound_hits", np.zeros(estimate.runs)), dtype=np.int64
    )
    for stream in STREAM_COLUMNS:
        metrics[f"implausible_{stream}"] = removed[stream]
    if acc.chunks == 0:
        acc.flops = _modelled_flops(estimate, log, acc.rate_hz)
        acc.duration_s = float(log.duration)
    runs = [int(r) for r in log.meta.get("run_indices", range(log.runs))]
    acc.tables.append(results_table(acc.keys, runs, metrics))
    if log.truth is not None:
        if acc.series is None:
            acc.series = SeriesMerger()
        acc.series.add(log, estimate, nees)
    if acc.tum_dir is not None:
        acc.tum_files += export_tum(acc.tum_dir, log, estimate)
    acc.metrics_s += time.perf_counter() - started
    acc.chunks += 1
    acc.last = (log, estimate)


def _finish(acc: _Accumulator, runs: int, memory: dict[str, Any]) -> JobOutput:
    table = pd.concat(acc.tables, ignore_index=True)
    duration = max(acc.duration_s, 1e-9)
    table["cpu_s_per_sim_s"] = acc.scheme_cpu_s / duration if runs == 1 else math.nan
    table["batch_cpu_s_per_sim_s"] = acc.scheme_cpu_s / (runs * duration)
    table["flops_per_sim_s"] = acc.flops
    for metric in PLAUSIBILITY_METRICS:
        table[metric.name] = table[metric.name].astype(np.int64)
    single = acc.chunks == 1 and acc.last is not None
    series = acc.reference_series if acc.series is None else acc.series.result()
    return JobOutput(
        table=table,
        series=series,
        estimate=acc.last[1] if single and acc.last else None,
        log=acc.last[0] if single and acc.last else None,
        timings={
            "scheme_cpu_s": acc.scheme_cpu_s,
            "estimate_s": acc.scheme_wall_s,
            "metrics_s": acc.metrics_s,
        },
        memory=memory,
        notes=acc.notes,
        tum_files=acc.tum_files,
        alignment=acc.alignment,
    )


def compare_log(
    log: SensorLog,
    scheme: Scheme,
    keys: dict[str, Any],
    *,
    faults: FaultInjection,
    plausibility: PlausibilityCheck,
    tum_dir: Path | None = None,
    align: str = "auto",
) -> JobOutput:
    """The job on a given log (a recorded one): one chunk, scored against its truth or its
    reference (aligned as ``align`` says, ``metrics.align``)."""
    acc = _Accumulator(
        keys=keys, rate_hz=float(keys["filter_rate_hz"]), tum_dir=tum_dir, align=align
    )
    _estimate_chunk(acc, *_prepared(log, faults, plausibility), scheme)
    return _finish(acc, log.runs, {"chunks": [log.runs]})


@dataclass(frozen=True)
class ChunkedRuns:
    """How a simulated job splits its runs: the budget and the modelled bytes per run."""

    runs: list[int]
    budget_bytes: int
    modelled_bytes_per_run: int


def plan_runs(
    truth: Truth, sensors: SensorSuite, filter_rate_hz: float, runs: list[int], budget_bytes: int
) -> ChunkedRuns:
    """The memory model's bytes per run for this scenario, sensor grade and filter rate."""
    duration = float(truth.t[-1] - truth.t[0])
    models = sensors.sensors
    nav = models.get("encoders") or models.get("gyro")
    nav_rate = float(nav.rate_hz) if nav is not None else 100.0
    values = sum(
        float(m.rate_hz) * duration * len(STREAM_COLUMNS[name][0]) for name, m in models.items()
    )
    per_run = estimated_bytes_per_run(
        nav_steps=int(nav_rate * duration),
        updates=int(min(filter_rate_hz, nav_rate) * duration),
        sensor_values=int(values),
    )
    return ChunkedRuns(runs=runs, budget_bytes=budget_bytes, modelled_bytes_per_run=per_run)


def compare_simulated(
    scenario: Scenario,
    sensors: SensorSuite,
    scheme: Scheme,
    keys: dict[str, Any],
    *,
    runs: int,
    seed: int,
    budget_bytes: int,
    first_run: int = 0,
    faults: FaultInjection,
    plausibility: PlausibilityCheck,
    tum_dir: Path | None = None,
    progress: Callable[[str], None] = log_.info,
    against: str = "truth",
    align: str = "auto",
    scheme_for_run: Callable[[SensorLog], Scheme] | None = None,
    simulation_key: str | None = None,
) -> JobOutput:
    """Simulate and estimate runs ``first_run`` … ``first_run + runs − 1`` in chunks that fit
    ``budget_bytes``; scored against the truth, or (``against="reference"``) against the grade's
    simulated reference sensor like a recorded log's GPS, aligned as ``align`` says.
    ``scheme_for_run``: a scheme per run, built from that run's own log (``tuning=identified``:
    every run is identified from itself, as each recorded log is); runs then go one at a time.
    ``simulation_key``: what determines the simulation (module doc), None to neither keep nor
    reuse it."""
    started = time.perf_counter()
    truth = _SIMULATIONS.truth_for(simulation_key, scenario)
    indices = list(range(first_run, first_run + runs))
    plan = plan_runs(truth, sensors, float(keys["filter_rate_hz"]), indices, budget_bytes)
    baseline = current_rss_bytes() or 0
    planner = ChunkPlanner(
        plan.runs,
        budget_bytes,
        plan.modelled_bytes_per_run,
        baseline,
        max_runs_per_chunk=None if scheme_for_run is None else 1,
    )
    acc = _Accumulator(
        keys=keys,
        rate_hz=float(keys["filter_rate_hz"]),
        tum_dir=tum_dir,
        align=align,
        against=against,
    )
    simulate_s = time.perf_counter() - started
    chunked = not planner.fits_in_one_chunk()
    keep = simulation_key if not chunked and scheme_for_run is None else None
    if keep is None:
        _SIMULATIONS.prepared = None  # not this job's to reuse: free it before the chunks
    reused = keep is not None and _SIMULATIONS.prepared is not None
    for chunk in planner.chunks():
        if chunked:
            progress(
                f"runs {chunk[0]}–{chunk[-1]} of {runs} (memory budget {budget_bytes / 2**30:.2f} GiB)"
            )
        measured = reset_peak_rss()
        own = scheme
        if reused and _SIMULATIONS.prepared is not None:
            prepared = _SIMULATIONS.prepared
        else:
            t0 = time.perf_counter()
            log = simulate(scenario, sensors, runs=chunk, seed=seed, truth=truth)
            simulate_s += time.perf_counter() - t0
            if scheme_for_run is not None:
                own = scheme_for_run(log)
            prepared = _prepared(log, faults, plausibility)
            del log
            if keep is not None:
                _SIMULATIONS.store(keep, prepared)
        _estimate_chunk(acc, *prepared, own)
        del prepared
        if chunked:
            acc.last = None  # free the chunk before the next one
        planner.observe(len(chunk), peak_rss_bytes() if measured else None)
    memory = {
        "budget_bytes": int(budget_bytes),
        "baseline_rss_bytes": int(baseline),
        "modelled_bytes_per_run": int(plan.modelled_bytes_per_run),
        "measured_bytes_per_run": float(planner.measured_bytes_per_run),
        "chunks": planner.chunk_sizes,
        "peak_rss_bytes": planner.peaks,
    }
    output = _finish(acc, runs, memory)
    output.timings["simulate_s"] = simulate_s
    output.timings["simulation_reused"] = float(reused)
    return output
