"""The generated findings: winner per rate, significance, rate ratio, paper comparison."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from report_support import final_errors, results_frame, write_sweep
from scipy.stats import t as student_t

from fusion_arch.reporting.aggregate import (
    Statistic,
    load_sweep,
    mean_confidence_interval,
    summarize,
)
from fusion_arch.reporting.findings import choose_rate, findings, rate_ratio, winners


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory: pytest.TempPathFactory):
    root = tmp_path_factory.mktemp("sweep")
    write_sweep(root)
    sweep = load_sweep(root)
    summary = summarize(sweep)
    key = ("paper_corridor", "mems_2012", "field_strength")
    return sweep, summary, findings(sweep, summary, {key: 10.0})


def sentence_at(text: str, rate: str) -> str:
    """The winner sentence of one rate (they follow each other, each starting with "At ")."""
    start = text.index(f"At {rate} Hz, ")
    end = text.find(" At ", start + 1)
    return text[start:] if end < 0 else text[start:end]


def test_winner_per_rate(synthetic) -> None:
    _, summary, paragraphs = synthetic
    text = paragraphs[0]
    assert [w.scheme for w in winners(summary)] == [
        "indirect_feedback",
        "indirect_feedback",
        "direct_filter",
    ]
    at_1 = sentence_at(text, "1")
    assert at_1.startswith("At 1 Hz, **indirect_feedback** has the lowest mean final error")
    assert "runner-up direct_filter" in at_1 and "significant (the confidence" in at_1
    assert "0.15 m (75 %) below" in at_1  # 0.20 − 0.05, relative to the runner-up
    at_10 = sentence_at(text, "10")
    assert "**indirect_feedback**" in at_10 and "within the confidence intervals" in at_10
    at_100 = sentence_at(text, "100")
    assert "**direct_filter**" in at_100 and "runner-up indirect_feedback" in at_100
    assert "is significant" in at_100


def test_rate_change_and_constant_baseline(synthetic) -> None:
    _, _, paragraphs = synthetic
    text = " ".join(paragraphs)
    assert "From the highest filter rate (100 Hz) to the lowest (1 Hz)" in text
    # indirect_feedback: 0.30 m → 0.05 m, a factor 1/6, CI entirely below 1
    assert "indirect_feedback ×0.167 (95 % CI" in text and "significantly better" in text
    assert "direct_filter ×4 (95 % CI" in text and "significantly worse" in text
    assert "dead_reckoning gives identical results at every rate" in text


def test_rate_ratio_delta_method_by_hand() -> None:
    low, high = [1.0, 1.2, 0.8, 1.1], [2.0, 2.5, 1.5, 2.2]
    ratio = rate_ratio(mean_confidence_interval(low), mean_confidence_interval(high))
    m_lo, m_hi = np.mean(low), np.mean(high)
    se_lo, se_hi = np.std(low, ddof=1) / 2, np.std(high, ddof=1) / 2
    r = m_lo / m_hi
    expected = student_t.ppf(0.975, 3) * r * math.sqrt((se_lo / m_lo) ** 2 + (se_hi / m_hi) ** 2)
    assert ratio.mean == pytest.approx(r)
    assert ratio.half_width == pytest.approx(expected, rel=1e-9)
    assert not rate_ratio(Statistic(1, 1.0, math.nan), Statistic(1, 2.0, math.nan)).has_interval


def test_compass_and_paper_comparison(synthetic) -> None:
    sweep, _, paragraphs = synthetic
    text = " ".join(paragraphs)
    assert "Compass gating `field_strength` in indirect_feedback at 10 Hz accepted" in text
    frame = results_frame("indirect_feedback", 10.0)
    cross = mean_confidence_interval(np.abs(frame["final_err_cross_m"]))
    along = mean_confidence_interval(np.abs(frame["final_err_along_m"]))
    assert "4 cm cross-track (Y) and 15 cm along-track (X)" in text
    assert f"mean |cross-track| {cross.mean * 100:.3g} cm (95 % CI" in text
    assert f"mean |along-track| {along.mean * 100:.3g} cm (95 % CI" in text
    assert sweep.runs["final_err_cross_m"].lt(0).any()  # the absolute value matters


def test_no_paper_rate_says_so(tmp_path: Path) -> None:
    write_sweep(tmp_path, rates=[1.0, 100.0])
    sweep = load_sweep(tmp_path)
    summary = summarize(sweep)
    key = ("paper_corridor", "mems_2012", "field_strength")
    text = " ".join(findings(sweep, summary, {key: 1.0}))
    assert "no indirect_feedback job at 10 Hz, so there is no direct comparison" in text


def test_several_studies_get_a_comparison_and_labelled_paragraphs(tmp_path: Path) -> None:
    write_sweep(tmp_path / "a", gating="field_strength")
    write_sweep(tmp_path / "b", gating="chi2", error_scale=2.0)  # chi2: every error doubled
    sweep = load_sweep(tmp_path)
    summary = summarize(sweep)
    rates = {("paper_corridor", "mems_2012", g): 10.0 for g in ("chi2", "field_strength")}
    paragraphs = findings(sweep, summary, rates)
    cross = paragraphs[0]
    assert cross.startswith("**Across gating** (mean final error at 10 Hz): ")
    # dead reckoning 0.5 ± 0.0196 m vs 1.0 ± 0.039 m: significant; indirect_feedback at
    # 10 Hz 0.1 ± 0.098 m vs 0.2 ± 0.196 m: overlapping
    assert (
        "dead_reckoning is most accurate with gating field_strength, 0.5 m (95 % CI 0.48 to "
        "0.52 m), against 1 m (95 % CI 0.961 to 1.04 m) with gating chi2 (significant)"
    ) in cross
    assert (
        "indirect_feedback is most accurate with gating field_strength, 0.1 m (95 % CI"
    ) in cross and "with gating chi2 (within the confidence intervals)" in cross
    labelled = [p for p in paragraphs if p.startswith("**scenario paper_corridor")]
    assert [p.split(".**")[0] for p in labelled] == [
        "**scenario paper_corridor, sensors mems_2012, gating chi2",
        "**scenario paper_corridor, sensors mems_2012, gating field_strength",
    ]


def test_choose_rate() -> None:
    assert choose_rate([1.0, 10.0, 100.0]) == 10.0
    assert choose_rate([2.0, 5.0, 50.0]) == 2.0
    assert choose_rate([2.0, 5.0, 50.0], requested=50.0) == 50.0
    assert math.isnan(choose_rate([]))


def test_final_errors_pattern_is_what_the_findings_rely_on() -> None:
    assert final_errors("indirect_feedback", 1.0).mean() == pytest.approx(0.05)
    assert (
        final_errors("dead_reckoning", 1.0).tolist()
        == final_errors("dead_reckoning", 100.0).tolist()
    )


def test_paper_comparison_only_for_the_paper_corridor() -> None:
    import pandas as pd

    from fusion_arch.reporting.findings import _paper_sentence

    runs = pd.DataFrame(
        {
            "scheme": ["indirect_feedback"] * 3,
            "filter_rate_hz": [10.0] * 3,
            "scenario": ["figure_eight"] * 3,
            "final_err_along_m": [0.01, 0.02, 0.03],
            "final_err_cross_m": [0.01, 0.0, -0.01],
        }
    )
    assert _paper_sentence(runs) == ""
    assert "4 cm" in _paper_sentence(runs.assign(scenario="paper_corridor"))


def test_an_unscored_log_says_so_instead_of_comparing(tmp_path: Path) -> None:
    """A recorded log without truth or reference (NaN final errors at every rate): the findings
    say it is not scored, never that the schemes give identical results or who wins."""
    write_sweep(tmp_path, scenario="jackal_test2", error_scale=math.nan)
    sweep = load_sweep(tmp_path)
    summary = summarize(sweep)
    text = " ".join(findings(sweep, summary, {("jackal_test2", "mems_2012", "field_strength"): 10}))
    assert text.startswith("Not scored: the log has neither truth nor a reference")
    assert "identical results" not in text and "lowest mean final error" not in text
