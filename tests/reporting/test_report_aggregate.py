"""Aggregation of a sweep folder: which folders count, the summary columns, the CI arithmetic."""

from __future__ import annotations

import math
import statistics
from pathlib import Path

import numpy as np
import pytest
from report_support import RUNS, results_frame, write_job, write_sweep
from scipy.stats import t as student_t

from fusion_arch.reporting.aggregate import (
    COST_METRICS,
    COUNT_METRICS,
    GROUP_KEYS,
    INPUT_METRICS,
    MAIN_METRICS,
    PARAMETER_METRICS,
    ReportError,
    load_sweep,
    mean_confidence_interval,
    summarize,
)
from fusion_arch.reporting.report import ACCURACY_COLUMNS, CONSISTENCY_COLUMNS, COST_COLUMNS


def hand_ci(values: list[float]) -> tuple[float, float]:
    """Mean and 95 % half-width by a second route (statistics module, explicit formula)."""
    n = len(values)
    return statistics.fmean(values), student_t.ppf(0.975, n - 1) * statistics.stdev(
        values
    ) / math.sqrt(n)


def test_mean_confidence_interval_matches_hand_computation() -> None:
    values = [0.12, 0.15, 0.11, 0.19, 0.13, 0.16]
    stat = mean_confidence_interval(values)
    mean, half = hand_ci(values)
    assert stat.n == 6
    assert stat.mean == pytest.approx(mean, rel=1e-12)
    assert stat.half_width == pytest.approx(half, rel=1e-12)
    # t(0.975, 5) = 2.5706: the interval is wider than the normal-theory 1.96 s/√n
    assert stat.half_width > 1.96 * statistics.stdev(values) / math.sqrt(6) * 1.3


def test_mean_confidence_interval_ignores_nan_and_handles_small_n() -> None:
    with_nan = mean_confidence_interval([1.0, np.nan, 3.0, np.inf])
    assert with_nan.n == 2 and with_nan.mean == 2.0
    assert with_nan.half_width == pytest.approx(
        student_t.ppf(0.975, 1) * math.sqrt(2) / math.sqrt(2)
    )
    single = mean_confidence_interval([4.0])
    assert single.n == 1 and single.mean == 4.0 and math.isnan(single.half_width)
    assert not single.has_interval
    empty = mean_confidence_interval([np.nan])
    assert empty.n == 0 and math.isnan(empty.mean)


def test_load_sweep_ignores_folders_without_results(tmp_path: Path) -> None:
    jobs = write_sweep(tmp_path)
    (tmp_path / ".hydra" / "results.parquet").write_bytes(b"hidden folders are not jobs")
    sweep = load_sweep(tmp_path)
    assert [j.name for j in sweep.jobs] == [str(i) for i in range(len(jobs))]
    assert len(sweep.runs) == len(jobs) * RUNS
    assert set(sweep.runs["job"]) == {str(i) for i in range(len(jobs))}
    assert sweep.multirun is not None and sweep.notes == []


def test_unreadable_results_are_noted_not_fatal(tmp_path: Path) -> None:
    write_sweep(tmp_path, schemes=["indirect_feedback"], rates=[10.0])
    bad = tmp_path / "9"
    bad.mkdir()
    (bad / "results.parquet").write_bytes(b"not parquet")
    sweep = load_sweep(tmp_path)
    assert [j.name for j in sweep.jobs] == ["0"]
    assert any("`9/results.parquet` is unreadable" in note for note in sweep.notes)


@pytest.mark.parametrize("make", ["missing", "empty", "file"])
def test_no_results_is_a_report_error(tmp_path: Path, make: str) -> None:
    target = tmp_path / "sweep"
    if make == "empty":
        (target / ".hydra").mkdir(parents=True)
    elif make == "file":
        target.write_text("x")
    with pytest.raises(ReportError, match=r"no results\.parquet under .*run a sweep first"):
        load_sweep(target)


def test_summary_columns(tmp_path: Path) -> None:
    write_sweep(tmp_path)
    summary = summarize(load_sweep(tmp_path))
    expected = [*GROUP_KEYS, "n_runs", "n_jobs", "diverged_fraction"]
    for metric in (*MAIN_METRICS, *PARAMETER_METRICS, *INPUT_METRICS, *COUNT_METRICS):
        expected += [f"{metric}_mean", f"{metric}_ci95", f"{metric}_n"]
    assert list(summary.columns) == expected
    assert len(summary) == 9 and (summary["n_runs"] == RUNS).all()
    table_metrics = [m for m, _ in ACCURACY_COLUMNS + CONSISTENCY_COLUMNS + COST_COLUMNS]
    assert sorted(table_metrics) == sorted(MAIN_METRICS)


def test_cost_metrics_are_reduced_over_jobs(tmp_path: Path) -> None:
    # the same configuration twice (two seeds): cost n = 2 jobs, accuracy n = 2 × RUNS runs
    write_job(tmp_path / "0", "indirect_feedback", 10.0, seed=7)
    write_job(tmp_path / "1", "indirect_feedback", 10.0, seed=8)
    row = summarize(load_sweep(tmp_path)).iloc[0]
    assert row["n_runs"] == 2 * RUNS and row["n_jobs"] == 2
    assert row["final_err_m_n"] == 2 * RUNS
    for metric in COST_METRICS:
        assert row[f"{metric}_n"] == 2
    cpu = [1e-2 * 1.07, 1e-2 * 1.08]
    assert row["cpu_s_per_sim_s_mean"] == pytest.approx(np.mean(cpu))
    assert row["cpu_s_per_sim_s_ci95"] == pytest.approx(hand_ci(cpu)[1])
    assert row["batch_cpu_s_per_sim_s_mean"] == pytest.approx(np.mean(cpu) / 10)
    assert row["flops_per_sim_s_ci95"] == 0.0


def test_diverged_fraction_and_backend_key(tmp_path: Path) -> None:
    write_job(tmp_path / "0", "indirect_feedback", 10.0)
    frame = results_frame("indirect_feedback", 10.0)
    frame["backend"] = "filterpy"
    frame.loc[[0, 3], "diverged"] = True
    (tmp_path / "1").mkdir()
    frame.to_parquet(tmp_path / "1" / "results.parquet")
    sweep = load_sweep(tmp_path)
    assert "backend" in sweep.group_keys  # two backends: not mixed in one row
    summary = summarize(sweep).set_index("backend")
    assert summary.loc["filterpy", "diverged_fraction"] == pytest.approx(2 / RUNS)
    assert summary.loc["numpy", "diverged_fraction"] == 0.0
    assert any("no meta.json" in note for note in sweep.notes)
