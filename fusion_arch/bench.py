"""Benchmark of the filtering schemes against a straightforward filterpy loop (issue 12).

    python -m fusion_arch.bench                      # K = 1 and K = 1000 per scheme, long log
    python -m fusion_arch.bench --study              # also the paper study's wall time (slow)
    python -m fusion_arch.bench --schemes indirect_feedback direct_filter --rates 10 \
        --batch-runs 0 --long-log-minutes          # only the K = 1 rows of two schemes

Every figure is a *ratio measured in the same run* (the machine is shared; absolute times are
noise). What is measured:

* **K = 1** (``--scenario``, default ``waypoint_tour``): process time of ``scheme.run`` per
  filter update (the least of five runs), and the same for a straightforward filterpy loop of
  the same model size (:func:`filterpy_loop`: per update the product of the block's J per-step
  n×n transitions, one ``KalmanFilter.predict`` and one ``KalmanFilter.update`` of the scheme's
  mean number of rows; J, n and the rows come from the scheme's own run). ``ratio`` = scheme /
  loop.
* **K = 1000** (``--batch-scenario``, default ``paper_corridor``): the batched scheme's process
  time per run and update, against the same loop (which is K = 1 by construction).
* **study** (``--study``): wall time of ``fusion-arch -m experiment=paper_reproduction
  mc.runs=100`` in a temporary sweep folder.
* **long log** (``--long-log-minutes``, default 5 20 60): a ``waypoint_tour``-like log (the tour
  repeated) of that length at the sensors' rates, simulated in one child process and saved
  without truth, then estimated by ``indirect_feedback`` at 10 Hz, K = 1, in a fresh child process
  that reports the scheme's wall and process time and the child's peak RSS (``VmHWM``).

Profiling (issue 12 asks for the command, not the profile)::

    py-spy record -r 200 -f raw -o /tmp/profile.txt -- python -m fusion_arch.bench \
        --schemes indirect_feedback --rates 10 --batch-runs 0 --long-log-minutes

and aggregate the raw stacks by function (inclusive samples below ``FilteringScheme._estimate``).
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path

import numpy as np
from filterpy.kalman import KalmanFilter
from hydra.utils import instantiate
from omegaconf import OmegaConf

from fusion_arch.log import SensorLog
from fusion_arch.memory import peak_rss_bytes
from fusion_arch.paths import config_dir
from fusion_arch.scenarios.base import Scenario
from fusion_arch.schemes.base import FilteringScheme, FilterSettings, Scheme
from fusion_arch.simulation import simulate

__all__ = [
    "LoopSize",
    "SchemeTiming",
    "filterpy_loop",
    "long_log_scenario",
    "make_scheme",
    "time_scheme",
]

SENSORS, GATING, SEED = "mems_2012", "field_strength", 2012
#: the schemes with a Kalman filter (the baselines have no filter step to compare)
DEFAULT_SCHEMES = (
    "indirect_feedback",
    "indirect_feedforward",
    "direct_filter",
    "direct_prefilter",
    "invariant_ekf",
)


@cache
def _component(group: str, name: str):
    return instantiate(OmegaConf.load(config_dir() / group / f"{name}.yaml"))


def make_scheme(name: str, rate_hz: float, backend: str = "numpy", **filter_options) -> Scheme:
    """The scheme ``conf/scheme/<name>.yaml`` with the mems_2012 tuning and field-strength gate."""
    from fusion_arch.experiment import instantiate_scheme

    return instantiate_scheme(
        OmegaConf.load(config_dir() / "scheme" / f"{name}.yaml"),
        FilterSettings.from_config(rate_hz, backend, **filter_options),
        _component("gating", GATING),
        _component("sensors", SENSORS),
    )


@cache
def simulated_log(scenario: str, runs: int) -> SensorLog:
    """K runs of ``conf/scenario/<scenario>.yaml`` with the mems_2012 sensors (seed 2012)."""
    return simulate(
        _component("scenario", scenario), _component("sensors", SENSORS), runs=runs, seed=SEED
    )


@dataclass(frozen=True)
class LoopSize:
    """Size of the filter problem per update: J nav steps, n states, m measurement rows."""

    steps_per_update: int
    state_dim: int
    rows: int


@dataclass(frozen=True)
class SchemeTiming:
    """One scheme run: process seconds of ``scheme.run``, updates, runs K and the loop size."""

    cpu_s: float
    wall_s: float
    updates: int
    runs: int
    size: LoopSize

    @property
    def per_update_per_run_s(self) -> float:
        return self.cpu_s / (self.updates * self.runs)


def time_scheme(scheme: Scheme, log: SensorLog, repeats: int = 1) -> SchemeTiming:
    """Process and wall time of ``scheme.run(log)`` (the least of ``repeats`` runs, as
    :func:`filterpy_loop` takes the least of its repeats) and the size of its filter problem."""
    scheme.prepare()
    cpu, wall = math.inf, math.inf
    for _ in range(max(1, repeats)):
        cpu0, wall0 = time.process_time(), time.perf_counter()
        estimate = scheme.run(log)
        cpu = min(cpu, time.process_time() - cpu0)
        wall = min(wall, time.perf_counter() - wall0)
    updates = int(estimate.counts.get("filter_updates", 0))
    steps = int(estimate.counts.get("navigation_steps", 0))
    state_dim = estimate.description.state_dim if estimate.description is not None else 0
    rows = float(np.nanmean(estimate.nis_dof)) if estimate.nis_dof.size else 0.0
    size = LoopSize(
        steps_per_update=max(1, round(steps / max(updates, 1))),
        state_dim=max(1, int(state_dim)),
        rows=max(1, math.ceil(rows)),
    )
    return SchemeTiming(cpu_s=cpu, wall_s=wall, updates=max(updates, 1), runs=log.runs, size=size)


def filterpy_loop(size: LoopSize, updates: int, seed: int = 0, repeats: int = 3) -> float:
    """Process seconds of a straightforward filterpy filter of ``size`` over ``updates`` updates
    (the least of ``repeats`` measurements: the loop is short, and the machine shared).

    Per update: Φ = F_J ⋯ F_1 (J dense n×n products of near-identity per-step transitions, the
    structure of an error-state model: identity plus a coupling of the first rows), then
    ``KalmanFilter.predict`` with Φ and ``KalmanFilter.update`` with m rows (filterpy's own
    inverse of S and Joseph-form covariance update). The model is synthetic: what counts is the
    number and size of the products, which equal the scheme's.
    """
    rng = np.random.default_rng(seed)
    n, m, steps = size.state_dim, size.rows, size.steps_per_update
    transitions = []
    for _ in range(steps):
        f = np.eye(n)
        f[: min(5, n), :] += 1e-3 * rng.standard_normal((min(5, n), n))
        transitions.append(f)
    kf = KalmanFilter(dim_x=n, dim_z=m)
    kf.P = np.eye(n) * 1e-2
    kf.Q = np.eye(n) * 1e-6
    kf.H = rng.standard_normal((m, n))
    kf.R = np.eye(m) * 1e-2
    measurements = 1e-2 * rng.standard_normal((updates, m))
    best = math.inf
    for _ in range(max(1, repeats)):
        kf.x = np.zeros((n, 1))
        kf.P = np.eye(n) * 1e-2
        started = time.process_time()
        for u in range(updates):
            phi = transitions[0]
            for f in transitions[1:]:
                phi = f @ phi
            kf.F = phi
            kf.predict()
            kf.update(measurements[u])
        best = min(best, time.process_time() - started)
    return best


# ---------------------------------------------------------------------------- long logs
def long_log_scenario(minutes: float, base: str = "waypoint_tour") -> Scenario:
    """``base`` with its motion primitives repeated until the motion lasts ``minutes``."""
    config = OmegaConf.load(config_dir() / "scenario" / f"{base}.yaml")
    single = _component("scenario", base)
    lap_s = float(single.generate_truth().t[-1])
    laps = max(1, math.ceil(60.0 * minutes / lap_s))
    config.primitives = list(config.primitives) * laps
    config.name = f"{base}_x{laps}"
    return instantiate(config)


def _simulate_long_log(minutes: float, path: Path, base: str) -> None:
    """Child: simulate one run of the long log and save it without truth."""
    scenario = long_log_scenario(minutes, base)
    log = simulate(scenario, _component("sensors", SENSORS), runs=1, seed=SEED)
    log.without_truth().save(path)


def _estimate_long_log(path: Path, rate_hz: float, scheme: str) -> dict[str, float]:
    """Child: load the log, run the scheme, report times and peak RSS."""
    log = SensorLog.load(path)
    # VmHWM (fusion_arch.memory), not ru_maxrss: Linux carries a process's maximum RSS across
    # execve, so a child of the bench reported the parent's peak (918 MB after the K = 1000
    # cases for a child that holds 321 MB)
    loaded_rss = peak_rss_bytes() or 0
    runner = make_scheme(scheme, rate_hz)
    runner.prepare()
    cpu0, wall0 = time.process_time(), time.perf_counter()
    estimate = runner.run(log)
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    return {
        "duration_s": float(log.duration),
        "scheme_wall_s": wall,
        "scheme_cpu_s": cpu,
        "peak_rss_mb": (peak_rss_bytes() or 0) / 2**20,
        "rss_after_load_mb": loaded_rss / 2**20,
        "output_mb": sum(
            np.asarray(getattr(estimate, f)).nbytes
            for f in ("t", "pose", "pose_covariance", "parameters", "parameter_std", "nis")
        )
        / 2**20,
    }


def long_log(
    minutes: float, workdir: Path, rate_hz: float = 10.0, base: str = "waypoint_tour"
) -> dict[str, float]:
    """Simulate (child 1) and estimate (child 2) a long log of ``base`` repeated; the estimate
    child's report."""
    path = workdir / f"long_{base}_{minutes:g}min.npz"
    if not path.exists():
        _child(["_simulate", str(minutes), str(path), base])
    report = json.loads(_child(["_estimate", str(path), str(rate_hz), "indirect_feedback"]))
    return {"minutes": minutes, **report}


def _child(arguments: Sequence[str]) -> str:
    done = subprocess.run(
        [sys.executable, "-m", "fusion_arch.bench", *arguments],
        check=True,
        capture_output=True,
        text=True,
    )
    return done.stdout.strip().splitlines()[-1] if done.stdout.strip() else ""


# ---------------------------------------------------------------------------- study
def study_wall_time(runs: int = 100) -> float:
    """Wall seconds of ``fusion-arch -m experiment=paper_reproduction mc.runs=<runs>``."""
    executable = Path(sys.executable).with_name("fusion-arch")
    command = str(executable) if executable.exists() else shutil.which("fusion-arch")
    if command is None:
        raise RuntimeError("the fusion-arch command is not installed")
    with tempfile.TemporaryDirectory() as folder:
        started = time.perf_counter()
        subprocess.run(
            [
                command,
                "-m",
                "experiment=paper_reproduction",
                f"mc.runs={runs}",
                f"hydra.sweep.dir={folder}/sweep",
            ],
            check=True,
            capture_output=True,
            cwd=folder,
        )
        return time.perf_counter() - started


# ---------------------------------------------------------------------------- report
def _interleaved(scheme: Scheme, log: SensorLog, repeats: int) -> tuple[SchemeTiming, float]:
    """(the scheme's timing, the filterpy loop's process seconds per update), each the least
    of ``repeats`` measurements taken in turn — scheme, loop, scheme, loop … — so that a slow
    spell of the shared machine falls on both sides of the ratio, not on one."""
    timing = time_scheme(scheme, log, 1)
    loop_s = filterpy_loop(timing.size, timing.updates, repeats=1)
    for _ in range(max(1, repeats) - 1):
        again = time_scheme(scheme, log, 1)
        if again.cpu_s < timing.cpu_s:
            timing = replace(timing, cpu_s=again.cpu_s, wall_s=min(again.wall_s, timing.wall_s))
        loop_s = min(loop_s, filterpy_loop(timing.size, timing.updates, repeats=1))
    return timing, loop_s / timing.updates


def _scheme_rows(
    schemes: Sequence[str], rates: Sequence[float], scenario: str, runs: int, repeats: int = 1
) -> list[dict[str, float | str]]:
    log = simulated_log(scenario, runs)
    rows: list[dict[str, float | str]] = []
    for rate in rates:
        for name in schemes:
            scheme = make_scheme(name, rate)
            if not isinstance(scheme, FilteringScheme):
                continue
            timing, loop_s = _interleaved(scheme, log, repeats)
            rows.append(
                {
                    "scheme": name,
                    "rate_hz": rate,
                    "K": runs,
                    "n": timing.size.state_dim,
                    "J": timing.size.steps_per_update,
                    "m": timing.size.rows,
                    "scheme_us_per_update_run": 1e6 * timing.per_update_per_run_s,
                    "filterpy_loop_us_per_update": 1e6 * loop_s,
                    "ratio": timing.per_update_per_run_s / loop_s,
                    "scheme_cpu_s": timing.cpu_s,
                }
            )
    return rows


def _print_table(title: str, rows: list[dict[str, float | str]]) -> None:
    print(f"\n{title}")
    if not rows:
        print("  (none)")
        return
    keys = list(rows[0])
    print("  " + "  ".join(f"{k:>14}" for k in keys))
    for row in rows:
        cells = [f"{v:>14.4g}" if isinstance(v, float) else f"{v!s:>14}" for v in row.values()]
        print("  " + "  ".join(cells))
    sys.stdout.flush()


def _filtering_scheme_names() -> list[str]:
    """The ``conf/scheme/*.yaml`` whose scheme has a filter (the bench times only those)."""
    from hydra.utils import get_class

    names = []
    for path in sorted((config_dir() / "scheme").glob("*.yaml")):
        if issubclass(get_class(OmegaConf.load(path)["_target_"]), FilteringScheme):
            names.append(path.stem)
    return names


def _check_names(
    parser: argparse.ArgumentParser, what: str, names: Sequence[str], allowed: Sequence[str]
) -> None:
    """Exit with one line on stderr (status 2) if a name is not among ``allowed``."""
    unknown = [name for name in names if name not in allowed]
    if unknown:
        parser.exit(
            2,
            f"{parser.prog}: error: unknown {what} {unknown[0]!r} (several names are separated by"
            f" spaces); allowed: {', '.join(allowed)}\n",
        )


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "_simulate":
        _simulate_long_log(float(argv[1]), Path(argv[2]), argv[3])
        return 0
    if argv and argv[0] == "_estimate":
        print(json.dumps(_estimate_long_log(Path(argv[1]), float(argv[2]), argv[3])))
        return 0
    parser = argparse.ArgumentParser(prog="python -m fusion_arch.bench", description=__doc__)
    parser.add_argument("--schemes", nargs="*", default=list(DEFAULT_SCHEMES))
    parser.add_argument("--rates", nargs="*", type=float, default=[10.0])
    parser.add_argument("--scenario", default="waypoint_tour", help="scenario of the K = 1 rows")
    parser.add_argument("--batch-scenario", default="paper_corridor")
    parser.add_argument(
        "--batch-runs", type=int, default=1000, help="K of the batched rows (0: skip)"
    )
    parser.add_argument("--batch-rates", nargs="*", type=float, default=[10.0])
    parser.add_argument("--long-log-minutes", nargs="*", type=float, default=[5.0, 20.0, 60.0])
    parser.add_argument("--study", action="store_true", help="time the paper study (slow)")
    parser.add_argument("--json", type=Path, help="also write every figure to this file")
    args = parser.parse_args(argv)
    _check_names(parser, "filtering scheme", args.schemes, _filtering_scheme_names())
    scenarios = sorted(path.stem for path in (config_dir() / "scenario").glob("*.yaml"))
    _check_names(parser, "scenario", [args.scenario, args.batch_scenario], scenarios)

    results: dict[str, object] = {}
    results["K1"] = _scheme_rows(args.schemes, args.rates, args.scenario, 1, repeats=5)
    _print_table(f"K = 1 on {args.scenario} (per filter update)", results["K1"])
    if args.batch_runs > 0:
        results["batch"] = _scheme_rows(
            args.schemes, args.batch_rates, args.batch_scenario, args.batch_runs
        )
        _print_table(
            f"K = {args.batch_runs} on {args.batch_scenario} (per run and update)", results["batch"]
        )
    if args.long_log_minutes:
        # compile (or load) the kernels once here, so that each child loads them from numba's
        # disk cache: a child that compiles them holds LLVM's memory in its peak RSS
        make_scheme("indirect_feedback", 10.0).prepare()
        with tempfile.TemporaryDirectory() as folder:
            results["long_log"] = [long_log(m, Path(folder)) for m in args.long_log_minutes]
        _print_table("long log, indirect_feedback at 10 Hz, K = 1", results["long_log"])
    if args.study:
        results["study_wall_s"] = study_wall_time()
        print(f"\npaper study (mc.runs=100) wall: {results['study_wall_s']:.1f} s")
    if args.json is not None:
        args.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
