"""Issue 12's benchmark cases: scheme cost per filter update against a straightforward filterpy
loop of the same size, and a long log through ``indirect_feedback`` (``fusion_arch.bench``).

Two kinds of cases:

* unmarked *smoke* cases on small inputs (paper_corridor, K = 1 and K = 20; a one-minute log of the corridor repeated), so
  ``python -m pytest`` (CI: ``--benchmark-disable``, each body runs once) keeps every code path
  of ``fusion_arch.bench`` working;
* ``benchmark_case`` cases of the issue's sizes (waypoint_tour at K = 1, paper_corridor at
  K = 1000), run on demand::

    python -m pytest tests/benchmarks/test_bench_fusion_speed.py -m benchmark_case \
        --benchmark-enable --benchmark-json=/tmp/bench_speed.json

Compare ``extra_info['ratio']`` (scheme / filterpy loop per update and run, both measured in the
same case). Nothing here asserts a speed; the assertions check that the cases computed something.
"""

from __future__ import annotations

import numpy as np
import pytest

from fusion_arch.bench import (
    DEFAULT_SCHEMES,
    filterpy_loop,
    long_log,
    make_scheme,
    simulated_log,
    time_scheme,
)
from fusion_arch.memory import current_rss_bytes


def _scheme_case(benchmark, name: str, rate_hz: float, scenario: str, runs: int) -> None:
    log = simulated_log(scenario, runs)
    scheme = make_scheme(name, rate_hz)
    benchmark.group = f"{name} {rate_hz:g} Hz K={runs}"
    timing = benchmark.pedantic(time_scheme, args=(scheme, log), rounds=1, iterations=1)
    loop_s = filterpy_loop(timing.size, timing.updates) / timing.updates
    benchmark.extra_info.update(
        scheme_s_per_update_run=timing.per_update_per_run_s,
        filterpy_loop_s_per_update=loop_s,
        ratio=timing.per_update_per_run_s / loop_s,
        state_dim=timing.size.state_dim,
        steps_per_update=timing.size.steps_per_update,
        rows=timing.size.rows,
    )
    assert timing.updates > 0 and timing.cpu_s > 0 and loop_s > 0


@pytest.mark.parametrize("name", DEFAULT_SCHEMES)
def test_smoke_scheme_against_filterpy_loop(benchmark, name: str) -> None:
    _scheme_case(benchmark, name, 10.0, "paper_corridor", 1)


def test_smoke_batched_scheme(benchmark) -> None:
    _scheme_case(benchmark, "indirect_feedback", 10.0, "paper_corridor", 20)


def test_smoke_long_log(benchmark, tmp_path) -> None:
    """The child's own peak RSS, not its parent's: with 600 MB held here while it runs, the
    child (which needs ~0.3 GB) reports well below this process's resident memory (getrusage's
    ru_maxrss would report at least this process's peak: Linux keeps it across execve)."""
    held = np.ones(600 * 2**20 // 8)  # touched: resident
    report = benchmark.pedantic(
        long_log, args=(1.0, tmp_path, 10.0, "paper_corridor"), rounds=1, iterations=1
    )
    benchmark.extra_info.update(report)
    assert report["duration_s"] >= 60.0 and report["peak_rss_mb"] > 0
    parent_mb = (current_rss_bytes() or 0) / 2**20
    assert held[-1] == 1.0 and parent_mb > 600
    assert report["peak_rss_mb"] < parent_mb - 200, (report["peak_rss_mb"], parent_mb)


@pytest.mark.benchmark_case
@pytest.mark.parametrize("rate_hz", [1.0, 10.0, 100.0])
@pytest.mark.parametrize("name", DEFAULT_SCHEMES)
def test_bench_single_run_against_filterpy_loop(benchmark, name: str, rate_hz: float) -> None:
    _scheme_case(benchmark, name, rate_hz, "waypoint_tour", 1)


@pytest.mark.benchmark_case
@pytest.mark.parametrize("name", DEFAULT_SCHEMES)
def test_bench_batched_against_filterpy_loop(benchmark, name: str) -> None:
    _scheme_case(benchmark, name, 10.0, "paper_corridor", 1000)


@pytest.mark.benchmark_case
@pytest.mark.parametrize("minutes", [5.0, 20.0, 60.0])
def test_bench_long_log(benchmark, tmp_path, minutes: float) -> None:
    report = benchmark.pedantic(long_log, args=(minutes, tmp_path), rounds=1, iterations=1)
    benchmark.extra_info.update(report)
    assert report["duration_s"] >= 60.0 * minutes


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--schemes", "indirect_feedback,direct_filter"], "unknown filtering scheme 'indirect_"),
        (["--schemes", "dead_reckoning"], "unknown filtering scheme 'dead_reckoning'"),
        (["--scenario", "corridor"], "unknown scenario 'corridor'"),
    ],
)
def test_bench_refuses_unknown_names_in_one_line(capsys, argv: list[str], expected: str) -> None:
    """A comma-joined scheme list, a baseline (nothing to time against a filter) or a misspelt
    scenario: one line naming what is allowed, exit status 2, before any work (not a traceback
    from a missing YAML)."""
    from fusion_arch.bench import main

    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0] and "allowed: " in lines[0]
    allowed = lines[0].split("allowed: ")[1].split(", ")
    if "scheme" in expected:
        assert "indirect_feedback" in allowed and "dead_reckoning" not in allowed
