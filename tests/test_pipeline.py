"""The compare job's data path: chunks equal one batch, CPU time from the estimate, a renamed scheme."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_module

from fusion_arch.experiment import run
from fusion_arch.memory import ChunkPlanner, estimated_bytes_per_run
from fusion_arch.metrics.registry import METRICS
from fusion_arch.paths import CONFIG_MODULE
from fusion_arch.results import CONFIG_KEYS, results_schema

TIMING = ["cpu_s_per_sim_s", "batch_cpu_s_per_sim_s"]


def _run(overrides: list[str]) -> dict:
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        return run(compose(config_name="config", overrides=overrides))


@pytest.mark.parametrize("scheme", ["indirect_feedback", "direct_filter"])
def test_runs_in_chunks_equal_one_batch(tmp_path: Path, scheme: str) -> None:
    common = [f"scheme={scheme}", "mc.runs=5", "filter.rate_hz=5", "output.trajectories=tum"]
    whole = _run([*common, f"output.dir={tmp_path / 'whole'}"])
    # a budget below the process's own size: one run per chunk
    chunked = _run([*common, "job.memory_budget_gb=0.01", f"output.dir={tmp_path / 'chunked'}"])
    meta = json.loads((tmp_path / "chunked" / "meta.json").read_text())
    assert meta["memory"]["chunks"] == [1, 1, 1, 1, 1]
    assert json.loads((tmp_path / "whole" / "meta.json").read_text())["memory"]["chunks"] == [5]
    pd.testing.assert_frame_equal(
        chunked["results"].drop(columns=TIMING), whole["results"].drop(columns=TIMING)
    )
    with (
        np.load(tmp_path / "whole" / "series.npz") as a,
        np.load(tmp_path / "chunked" / "series.npz") as b,
    ):
        assert sorted(a.files) == sorted(b.files)
        for key in a.files:  # means over runs merged from chunks: equal up to rounding
            np.testing.assert_allclose(b[key], a[key], rtol=1e-12, atol=1e-15, err_msg=key)
    tum = sorted(p.name for p in (tmp_path / "chunked" / "trajectories").iterdir())
    assert tum == sorted(p.name for p in (tmp_path / "whole" / "trajectories").iterdir())
    assert len(tum) == 10 and tum[-1] == "run_0004_truth.tum"


def test_first_run_offsets_give_the_rows_of_one_big_job(tmp_path: Path) -> None:
    big = _run(["scheme=dead_reckoning", "mc.runs=4"])["results"].drop(columns=TIMING)
    parts = [
        _run(["scheme=dead_reckoning", "mc.runs=2", f"mc.first_run={first}"])["results"]
        for first in (0, 2)
    ]
    joined = pd.concat(parts, ignore_index=True).drop(columns=TIMING)
    pd.testing.assert_frame_equal(joined, big)


def test_cpu_time_of_one_run_only_in_a_one_run_job() -> None:
    single = _run(["mc.runs=1", "filter.rate_hz=10"])
    batch = _run(["mc.runs=3", "filter.rate_hz=10"])
    one = single["results"]
    assert np.isfinite(one["cpu_s_per_sim_s"]).all() and (one["cpu_s_per_sim_s"] > 0).all()
    assert (one["batch_cpu_s_per_sim_s"] == one["cpu_s_per_sim_s"]).all()
    three = batch["results"]
    assert three["cpu_s_per_sim_s"].isna().all()
    assert (three["batch_cpu_s_per_sim_s"] > 0).all() and three[
        "batch_cpu_s_per_sim_s"
    ].nunique() == 1


def test_cpu_time_is_measured_once_during_the_estimate(monkeypatch: pytest.MonkeyPatch) -> None:
    """The scheme runs once per chunk: no second run for the CPU-time column."""
    from fusion_arch.schemes.base import Scheme

    calls = []
    original = Scheme.run

    def counting(self, log):  # type: ignore[no-untyped-def]
        calls.append(log.runs)
        return original(self, log)

    monkeypatch.setattr(Scheme, "run", counting)
    _run(["mc.runs=1"])
    assert calls == [1]


def test_results_match_the_schema_and_meta_records_threads(tmp_path: Path) -> None:
    _run(["mc.runs=2", "job.threads=1", f"output.dir={tmp_path}"])
    table = pd.read_parquet(tmp_path / "results.parquet")
    schema = results_schema()
    assert list(table.columns) == [*CONFIG_KEYS, *(m.name for m in METRICS)]
    assert list(schema) == list(table.columns)
    for column, dtype in schema.items():
        kind = table[column].dtype.kind
        assert kind in {"float64": "f", "int64": "iu", "bool": "b", "string": "OSU"}[dtype], column
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta["threads"]["threads"] == 1 and meta["threads"]["source"] == "job.threads"
    assert meta["status"] == "complete" and "results.parquet" in meta["files"]
    assert meta["schema"] == "fusion_arch.results/4"


def test_chunk_planner_uses_measured_memory_after_the_first_chunk() -> None:
    planner = ChunkPlanner(
        list(range(100)), budget_bytes=1000, modelled_bytes_per_run=100, baseline_bytes=0
    )
    assert planner.runs_per_chunk() == 8  # 0.8 × 1000 / 100
    chunks = planner.chunks()
    first = next(chunks)
    assert first == list(range(8))
    planner.observe(len(first), peak_bytes=8 * 50)  # 50 bytes per run measured
    second = next(chunks)
    assert len(second) == int(800 / (1.15 * 50))
    assert estimated_bytes_per_run(10, 1, 100) == 200 * 10 + 500 + 32 * 100


def test_a_process_reuses_the_simulation_of_its_previous_job(tmp_path: Path) -> None:
    """A sweep worker runs scheme after scheme on one simulation: the second job takes the first
    one's prepared log (read-only) and its table equals a freshly simulated job's; a different
    seed is a different simulation."""
    from fusion_arch.pipeline import clear_simulation_cache

    def job(name: str, *extra: str) -> tuple[dict, float]:
        out = tmp_path / name
        result = _run(["mc.runs=3", "filter.rate_hz=5", f"output.dir={out}", *extra])
        meta = json.loads((out / "meta.json").read_text())
        return result, meta["timings"]["simulation_reused"]

    clear_simulation_cache()
    _, first = job("first", "scheme=indirect_feedback")
    reused, second = job("reused", "scheme=direct_filter")
    clear_simulation_cache()
    fresh, third = job("fresh", "scheme=direct_filter")
    assert (first, second, third) == (0.0, 1.0, 0.0)
    pd.testing.assert_frame_equal(
        reused["results"].drop(columns=TIMING), fresh["results"].drop(columns=TIMING)
    )
    with pytest.raises(ValueError, match="read-only"):
        reused["log"].streams["gyro"].values[0, 0, 0] = 0.0
    _, other_seed = job("seed", "scheme=direct_filter", "mc.seed=7")
    assert other_seed == 0.0
    # a job of the same simulation that runs in chunks neither reuses nor keeps it
    from fusion_arch import pipeline

    assert pipeline._SIMULATIONS.prepared is not None
    _, chunked = job("chunked", "scheme=direct_filter", "mc.seed=7", "job.memory_budget_gb=0.01")
    assert chunked == 0.0 and pipeline._SIMULATIONS.prepared is None
