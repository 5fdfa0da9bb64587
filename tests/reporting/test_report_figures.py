"""In-process reports on awkward sweeps: missing series, NaN-only data, several studies."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from report_support import FIGURE_FILES, write_job, write_sweep

from fusion_arch.reporting.aggregate import load_sweep, summarize
from fusion_arch.reporting.figures import make_figures
from fusion_arch.reporting.report import build_report


def test_missing_series_still_yields_tables_and_a_note(tmp_path: Path) -> None:
    # job 4 = direct_filter at 10 Hz has no series.npz
    write_sweep(tmp_path / "sweep", without_series=[4])
    result = build_report(tmp_path / "sweep", tmp_path / "out")
    summary = pd.read_csv(result.summary_csv)
    assert len(summary) == 9
    text = result.markdown.read_text(encoding="utf-8")
    assert "| direct_filter | 10 | 5 |" in text
    assert "job 4 (direct_filter, 10 Hz) has no series.npz" in text
    assert {f.kind for f in result.figures} == {Path(n).stem for n in FIGURE_FILES}
    # direct_filter's trajectory comes from its nearest other rate instead
    assert not result.skipped


def test_no_series_at_all_skips_time_series_figures_with_reasons(tmp_path: Path) -> None:
    write_sweep(tmp_path / "sweep", without_series=range(9))
    result = build_report(tmp_path / "sweep", tmp_path / "out")
    assert [f.kind for f in result.figures] == ["accuracy_vs_rate", "cost_vs_rate"]
    assert [s.kind for s in result.skipped] == [
        "trajectories",
        "heading_compass",
        "angular_rate",
        "parameter_convergence",
        "nees",
    ]
    text = result.markdown.read_text(encoding="utf-8")
    assert "Figures not drawn:" in text
    assert (
        "- heading_compass (scenario paper_corridor, sensors mems_2012, gating field_strength):"
        " no indirect_feedback job has series.npz with" in text
    )
    assert "## Findings" in text and "| indirect_feedback | 1 | 5 |" in text


def test_several_studies_get_one_figure_file_each_and_a_comparison(tmp_path: Path) -> None:
    write_sweep(tmp_path / "sweep" / "a", rates=[1.0, 10.0], gating="field_strength")
    write_sweep(tmp_path / "sweep" / "b", rates=[1.0, 10.0], gating="chi2")
    sweep = load_sweep(tmp_path / "sweep")
    rates = {("paper_corridor", "mems_2012", g): 10.0 for g in ("chi2", "field_strength")}
    kinds = ("accuracy_by_study", "accuracy_vs_rate", "nees")
    drawn, skipped = make_figures(sweep, summarize(sweep), tmp_path / "out", rates, kinds=kinds)
    assert not skipped
    assert sorted(Path(f.path).name for f in drawn) == [
        "accuracy_by_study.png",
        "accuracy_vs_rate--paper_corridor-mems_2012-chi2.png",
        "accuracy_vs_rate--paper_corridor-mems_2012-field_strength.png",
        "nees--paper_corridor-mems_2012-chi2.png",
        "nees--paper_corridor-mems_2012-field_strength.png",
    ]
    assert all((tmp_path / "out" / f.path).read_bytes().startswith(b"\x89PNG") for f in drawn)
    assert drawn[0].title == "Accuracy across studies at 10 Hz"
    assert drawn[1].title.endswith("gating chi2")


def test_single_rate_study_skips_the_rate_figures(tmp_path: Path) -> None:
    write_sweep(tmp_path / "sweep", rates=[10.0])
    sweep = load_sweep(tmp_path / "sweep")
    rates = {("paper_corridor", "mems_2012", "field_strength"): 10.0}
    kinds = ("accuracy_by_study", "accuracy_vs_rate", "cost_vs_rate")
    drawn, skipped = make_figures(sweep, summarize(sweep), tmp_path / "out", rates, kinds=kinds)
    assert drawn == []  # one study: no comparison across studies either
    assert [(s.kind, s.reason) for s in skipped] == [
        (kind, "only one filter rate (10 Hz) in this study; the tables hold its values")
        for kind in ("accuracy_vs_rate", "cost_vs_rate")
    ]


def test_nan_only_figure_data_is_skipped_not_crashing(tmp_path: Path) -> None:
    write_job(tmp_path / "sweep" / "0", "dead_reckoning", 1.0)
    write_job(tmp_path / "sweep" / "1", "dead_reckoning", 10.0)
    result = build_report(tmp_path / "sweep", tmp_path / "out")
    skipped = {s.kind: s.reason for s in result.skipped}
    assert skipped["nees"] == "no job has a finite nees_mean"
    assert "heading_compass" in skipped and "parameter_convergence" in skipped
    assert {"accuracy_vs_rate", "cost_vs_rate", "trajectories", "angular_rate"} <= {
        f.kind for f in result.figures
    }


def test_unreadable_series_is_noted(tmp_path: Path) -> None:
    write_sweep(tmp_path / "sweep", schemes=["indirect_feedback"], rates=[1.0, 10.0])
    series = tmp_path / "sweep" / "1" / "series.npz"
    series.write_bytes(series.read_bytes()[:200])  # a zip cut short
    result = build_report(tmp_path / "sweep", tmp_path / "out")
    assert any(
        n.startswith("job 1 (indirect_feedback, 10 Hz): series.npz is unreadable")
        for n in result.notes
    )
    # the time-series figures fall back to the 1 Hz job
    trajectories = next(f for f in result.figures if f.kind == "trajectories")
    assert "job 0 (indirect_feedback, 1 Hz)" in trajectories.caption


def test_requested_rate_selects_the_time_series_job(tmp_path: Path) -> None:
    write_sweep(tmp_path / "sweep", schemes=["indirect_feedback"])
    result = build_report(tmp_path / "sweep", tmp_path / "out", figure_rate_hz=100.0)
    heading = next(f for f in result.figures if f.kind == "heading_compass")
    assert "job 2 (indirect_feedback, 100 Hz)" in heading.caption


def test_malformed_series_arrays_skip_the_figure_with_a_reason(tmp_path: Path) -> None:
    write_job(tmp_path / "sweep" / "0", "indirect_feedback", 10.0)
    path = tmp_path / "sweep" / "0" / "series.npz"
    with np.load(path) as data:
        arrays = dict(data)
    arrays["param_mean"] = arrays["param_mean"][:, :4]  # 4 columns instead of 10
    arrays["truth_pose"] = arrays["truth_pose"][:, 0]  # 1-D instead of (M, 3)
    np.savez(path, **arrays)
    result = build_report(tmp_path / "sweep", tmp_path / "out")
    reasons = {s.kind: s.reason for s in result.skipped}
    assert reasons["parameter_convergence"] == "param_mean has shape (50, 4), expected (U, 10)"
    assert reasons["trajectories"].startswith("unexpected series data (IndexError")
    assert {"heading_compass", "angular_rate", "nees"} <= {f.kind for f in result.figures}


def test_a_report_into_an_earlier_reports_folder_removes_only_its_stale_figures(
    tmp_path: Path,
) -> None:
    write_sweep(tmp_path / "sweep")
    figures = tmp_path / "out" / "figures"
    figures.mkdir(parents=True)
    stale = figures / "trajectories--other_scenario-mems_2012-chi2.png"
    stale.write_bytes(b"\x89PNG")
    not_a_figure = figures / "notes.txt"
    not_a_figure.write_text("the user's", encoding="utf-8")
    not_a_report_figure = figures / "photo_of_the_robot.png"
    not_a_report_figure.write_bytes(b"\x89PNG")
    result = build_report(tmp_path / "sweep", tmp_path / "out")
    assert not stale.exists() and not_a_figure.exists() and not_a_report_figure.exists()
    assert sorted(p.name for p in figures.glob("*.png")) == sorted(
        [not_a_report_figure.name, *(Path(f.path).name for f in result.figures)]
    )
