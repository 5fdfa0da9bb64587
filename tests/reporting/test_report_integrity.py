"""Reports that cannot lie: incomplete sweeps, duplicated jobs, results of the wrong types."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest
from report_support import results_frame, write_job, write_sweep
from test_report_cli import run_cli

from fusion_arch.reporting.aggregate import ReportError, load_sweep, schema_violations, summarize

SCHEMES = ("dead_reckoning", "gyrodometry", "direct_prefilter", "direct_filter")
RATES = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)


def _manifest(root: Path, jobs: list[tuple[str, float]]) -> None:
    entries = [
        {"num": i, "overrides": [f"scheme={s}", f"filter.rate_hz={r:g}"]}
        for i, (s, r) in enumerate(jobs)
    ]
    document = {"format": "fusion_arch.sweep/1", "identity": "test", "jobs": entries}
    (root / "sweep.json").write_text(json.dumps(document))


def _partial_sweep(root: Path, done: int) -> list[tuple[str, float]]:
    """A 42-job sweep (6 schemes × 7 rates) of which only the first ``done`` jobs have results."""
    schemes = (*SCHEMES, "indirect_feedforward", "indirect_feedback")
    jobs = [(s, r) for s in schemes for r in RATES]
    for number, (scheme, rate) in enumerate(jobs[:done]):
        frame = results_frame("dead_reckoning", rate).assign(scheme=scheme)
        folder = root / str(number)
        folder.mkdir(parents=True)
        frame.to_parquet(folder / "results.parquet")
    (root / str(done)).mkdir()  # the job that was running when the sweep was interrupted
    (root / str(done) / ".hydra").mkdir()
    _manifest(root, jobs)
    return jobs


def test_partial_sweep_is_reported_as_n_of_m(tmp_path: Path) -> None:
    _partial_sweep(tmp_path / "sweep", 19)
    sweep = load_sweep(tmp_path / "sweep")
    assert sweep.expected_jobs == 42 and len(sweep.jobs) == 19 and not sweep.complete
    assert sweep.coverage() == "19 of 42 jobs"
    assert len(sweep.missing) == 23
    assert sweep.problems[0].startswith("Incomplete sweep: 19 of 42 jobs have results; missing:")
    assert "19 (scheme=direct_prefilter filter.rate_hz=50): no results" in sweep.problems[0]


def test_cli_says_n_of_m_on_stderr_and_in_the_report_and_strict_fails(tmp_path: Path) -> None:
    _partial_sweep(tmp_path / "sweep", 19)
    lenient = run_cli(str(tmp_path / "sweep"), "--out", str(tmp_path / "out"), ci=True)
    assert lenient.returncode == 0, lenient.stderr
    warning = [line for line in lenient.stderr.splitlines() if "warning" in line]
    assert len(warning) == 1 and "Incomplete sweep: 19 of 42 jobs" in warning[0]
    text = (tmp_path / "out" / "index.md").read_text(encoding="utf-8")
    assert "**Incomplete sweep: 19 of 42 jobs.**" in text
    assert "Jobs: **incomplete: 19 of 42 jobs**" in text
    strict = run_cli(str(tmp_path / "sweep"), "--out", str(tmp_path / "out2"), "--strict", ci=True)
    assert strict.returncode == 1
    assert strict.stderr.splitlines()[-1].startswith(
        "fusion-arch-report: error: --strict: 1 problem(s), the first: Incomplete sweep: 19 of 42"
    )
    assert "Traceback" not in strict.stderr


def test_complete_sweep_with_job_list_passes_strict(tmp_path: Path) -> None:
    jobs = write_sweep(tmp_path / "sweep", schemes=["indirect_feedback"], rates=[1.0, 10.0])
    _manifest(tmp_path / "sweep", jobs)
    done = run_cli(str(tmp_path / "sweep"), "--out", str(tmp_path / "out"), "--strict", ci=True)
    assert done.returncode == 0 and done.stderr == ""
    assert "Jobs: 2 of 2 jobs" in (tmp_path / "out" / "index.md").read_text(encoding="utf-8")


@pytest.mark.parametrize("layout", ["copy-of-a-job", "sweep-twice"])
def test_duplicated_jobs_are_refused(tmp_path: Path, layout: str) -> None:
    root = tmp_path / "sweep"
    if layout == "copy-of-a-job":
        write_sweep(root, schemes=["indirect_feedback"], rates=[10.0])
        shutil.copytree(root / "0", root / "0-copy")
    else:  # two copies of one sweep under one folder: n would double, the CI narrow
        write_sweep(root / "a", schemes=["indirect_feedback"], rates=[1.0, 10.0])
        write_sweep(root / "b", schemes=["indirect_feedback"], rates=[1.0, 10.0])
    with pytest.raises(ReportError, match=r"^duplicate runs: .* are copies of one job"):
        load_sweep(root)
    done = run_cli(str(root), "--out", str(tmp_path / "out"))
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert done.stderr.startswith("fusion-arch-report: error: duplicate runs: ")
    assert not (tmp_path / "out").exists()  # nothing written


def test_same_keys_different_configuration_is_refused(tmp_path: Path) -> None:
    """Two jobs whose configs differ in an override the table has no column for."""
    for number, ratio in enumerate((0.5, 2.0)):
        write_job(tmp_path / str(number), "indirect_feedback", 10.0)
        meta_path = tmp_path / str(number) / "meta.json"
        meta = json.loads(meta_path.read_text())
        meta["config_hash"] = f"hash-{ratio}"
        meta_path.write_text(json.dumps(meta))
    with pytest.raises(ReportError, match="same configuration keys but different configurations"):
        load_sweep(tmp_path)


def test_mistyped_results_are_not_coerced(tmp_path: Path) -> None:
    write_job(tmp_path / "0", "indirect_feedback", 10.0)
    frame = results_frame("direct_filter", 10.0)
    frame["diverged"] = frame["diverged"].astype(str)  # 'False': would count as True
    (tmp_path / "1").mkdir()
    frame.to_parquet(tmp_path / "1" / "results.parquet")
    (violation,) = schema_violations(frame)
    assert re.fullmatch(r"column diverged is (object|str), the schema says bool", violation)
    sweep = load_sweep(tmp_path)
    assert [j.name for j in sweep.jobs] == ["0"]
    assert any("`1/results.parquet` does not match the results schema" in p for p in sweep.problems)
    summary = summarize(sweep)
    assert summary["diverged_fraction"].tolist() == [0.0]
    strict = run_cli(str(tmp_path), "--out", str(tmp_path / "out"), "--strict", ci=True)
    assert strict.returncode == 1 and "schema says bool" in strict.stderr


def test_corrupt_results_are_a_warning_on_stderr(tmp_path: Path) -> None:
    write_sweep(tmp_path / "sweep", schemes=["indirect_feedback"], rates=[10.0])
    (tmp_path / "sweep" / "7").mkdir()
    (tmp_path / "sweep" / "7" / "results.parquet").write_bytes(b"PAR1 truncated")
    done = run_cli(str(tmp_path / "sweep"), "--out", str(tmp_path / "out"), ci=True)
    assert done.returncode == 0
    assert "warning: `7/results.parquet` is unreadable and was ignored" in done.stderr


def test_schema_accepts_what_the_runner_writes() -> None:
    frame = results_frame("indirect_feedback", 10.0)
    assert schema_violations(frame) == []
    assert schema_violations(frame.assign(seed=frame["seed"].astype(float))) == [
        "column seed is float64, the schema says int64"
    ]
