"""The report's "Findings": sentences generated from the summary, so they always match the data.

Rules (stated in the report too):

* **winner** at a filter rate = the scheme with the lowest mean ``final_err_m``; the difference to
  the runner-up is *significant* when the two 95 % confidence intervals do not overlap, else it is
  *within the confidence intervals* (a conservative test: non-overlap implies p < 0.05);
* **rate change** = mean error at the lowest rate / mean error at the highest rate, with a 95 %
  interval by the delta method, se(r) = r·√((se_lo/m_lo)² + (se_hi/m_hi)²) and Student t with
  min(n_lo, n_hi) − 1 degrees of freedom;
* **paper comparison**: Nasir & Roth (2012, §5) measured the final position of their robot
  (one real run) 4 cm cross-track (Y, toward the wall) and 15 cm along-track (X, along the
  corridor) from the desired end; here the mean absolute along-track and cross-track final errors of
  ``indirect_feedback`` at 10 Hz are set beside them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from fusion_arch.reporting.aggregate import (
    Statistic,
    Sweep,
    mean_confidence_interval,
    nearest_rate_rows,
    statistic,
    t_quantile,
    varying_study_keys,
)
from fusion_arch.reporting.cost_check import DISAGREEMENT_FACTOR, cost_check
from fusion_arch.reporting.text import format_ci, format_number, format_rate, study_label

__all__ = [
    "PAPER_ALONG_TRACK_M",
    "PAPER_CROSS_TRACK_M",
    "PAPER_RATE_HZ",
    "PAPER_SCHEME",
    "Winner",
    "choose_rate",
    "findings",
    "paper_comparison",
    "rate_ratio",
    "winners",
]

#: Nasir & Roth (2012) §5: final position 15 cm along the corridor (X) from the desired end.
PAPER_ALONG_TRACK_M = 0.15
#: … and 4 cm cross-track (Y, toward the wall).
PAPER_CROSS_TRACK_M = 0.04
#: The scenario of the paper's experiment (§5): the only one its end result compares with.
PAPER_SCENARIO = "paper_corridor"
#: The filter rate of the paper's experiment and its scheme.
PAPER_RATE_HZ = 10.0
PAPER_SCHEME = "indirect_feedback"
WINNER_METRIC = "final_err_m"
#: A study whose runs have no score (a recorded log with neither truth nor a reference).
UNSCORED_SENTENCE = (
    "Not scored: the log has neither truth nor a reference, so no accuracy can be compared"
    " (the estimates are in the job folders; divergence flags below come from the innovations)."
)


def choose_rate(rates: Sequence[float], requested: float | None = None) -> float:
    """The rate nearest ``requested`` if given, else the paper's 10 Hz if swept, else the lowest."""
    available = sorted({float(r) for r in rates if math.isfinite(float(r))})
    if not available:
        return math.nan
    if requested is not None:
        return min(available, key=lambda r: abs(r - requested))
    if any(math.isclose(r, PAPER_RATE_HZ) for r in available):
        return PAPER_RATE_HZ
    return available[0]


@dataclass(frozen=True)
class Winner:
    """The schemes at one rate of one study, ranked by mean final error (best first)."""

    rate: float
    ranked: list[tuple[str, Statistic]]

    @property
    def scheme(self) -> str:
        return self.ranked[0][0]

    @property
    def runner_up(self) -> str | None:
        return self.ranked[1][0] if len(self.ranked) > 1 else None

    @property
    def significant(self) -> bool | None:
        """True if the intervals do not overlap, False if they do, None if not assessable."""
        if len(self.ranked) < 2:
            return None
        best, second = self.ranked[0][1], self.ranked[1][1]
        if not (best.has_interval and second.has_interval):
            return None
        return best.high < second.low


def _study_rows(summary: pd.DataFrame, keys: Sequence[str], values: Sequence[Any]) -> pd.DataFrame:
    mask = np.ones(len(summary), dtype=bool)
    for key, value in zip(keys, values, strict=True):
        mask &= (summary[key] == value).to_numpy()
    return summary[mask]


def winners(rows: pd.DataFrame, metric: str = WINNER_METRIC) -> list[Winner]:
    """Per filter rate (ascending) the schemes ranked by mean ``metric`` (finite means only)."""
    out: list[Winner] = []
    for rate, at_rate in rows.groupby("filter_rate_hz", sort=True):
        ranked = [
            (_name(row), statistic(row, metric))
            for _, row in at_rate.iterrows()
            if math.isfinite(float(row[f"{metric}_mean"]))
        ]
        ranked.sort(key=lambda item: item[1].mean)
        if ranked:
            out.append(Winner(float(rate), ranked))
    return out


def _name(row: pd.Series) -> str:
    """The scheme, with its backend when the summary distinguishes backends."""
    if "backend" in row.index:
        return f"{row['scheme']} ({row['backend']})"
    return str(row["scheme"])


def _scheme_keys(rows: pd.DataFrame) -> list[str]:
    return ["scheme", "backend"] if "backend" in rows.columns else ["scheme"]


def _winner_sentence(winner: Winner) -> str:
    best_name, best = winner.ranked[0]
    head = f"At {format_rate(winner.rate)}, **{best_name}** has the lowest mean final error, "
    head += format_ci(best, "m")
    if winner.runner_up is None:
        return head + " (the only scheme at this rate)."
    second_name, second = winner.ranked[1]
    gap = second.mean - best.mean
    relative = f" ({100 * gap / second.mean:.0f} %)" if second.mean > 0 else ""
    text = (
        f"{head}, {format_number(gap)} m{relative} below the runner-up {second_name} at "
        f"{format_ci(second, 'm')}"
    )
    if winner.significant is None:
        return text + "; significance cannot be assessed without two runs of each."
    if winner.significant:
        return text + "; the difference is significant (the confidence intervals do not overlap)."
    return text + "; the difference is within the confidence intervals."


def rate_ratio(low_rate: Statistic, high_rate: Statistic) -> Statistic:
    """Ratio of means low/high with its delta-method 95 % half-width (module doc)."""
    if not (low_rate.n and high_rate.n) or high_rate.mean == 0:
        return Statistic(0, math.nan, math.nan)
    ratio = low_rate.mean / high_rate.mean
    n = min(low_rate.n, high_rate.n)
    if not (low_rate.has_interval and high_rate.has_interval) or low_rate.mean == 0:
        return Statistic(n, ratio, math.nan)
    se_low = low_rate.half_width / t_quantile(low_rate.n - 1)
    se_high = high_rate.half_width / t_quantile(high_rate.n - 1)
    relative = math.hypot(se_low / low_rate.mean, se_high / high_rate.mean)
    half = t_quantile(n - 1) * abs(ratio) * relative
    return Statistic(n, ratio, half)


def _identical_across_rates(runs: pd.DataFrame, metric: str) -> bool:
    """Every rate gave the same per-run values (a scheme that ignores the filter rate)."""
    by_rate = [
        g.sort_values(["seed", "run"])[metric].to_numpy() for _, g in runs.groupby("filter_rate_hz")
    ]
    first = by_rate[0]
    return all(v.shape == first.shape and np.array_equal(v, first, equal_nan=True) for v in by_rate)


def _rate_sentence(rows: pd.DataFrame, study_runs: pd.DataFrame) -> str | None:
    rates = sorted(rows["filter_rate_hz"].dropna().unique())
    if len(rates) < 2:
        return None
    low, high = float(rates[0]), float(rates[-1])
    parts: list[str] = []
    constant: list[str] = []
    scheme_keys = _scheme_keys(rows)
    for key_values, scheme_rows in rows.groupby(scheme_keys, sort=True):
        at = {float(r["filter_rate_hz"]): r for _, r in scheme_rows.iterrows()}
        if low not in at or high not in at:
            continue
        scheme = _name(scheme_rows.iloc[0])
        scheme_runs = _study_rows(study_runs, scheme_keys, key_values)
        if _identical_across_rates(scheme_runs, WINNER_METRIC):
            constant.append(scheme)
            continue
        lo_stat, hi_stat = statistic(at[low], WINNER_METRIC), statistic(at[high], WINNER_METRIC)
        ratio = rate_ratio(lo_stat, hi_stat)
        if ratio.has_interval:
            band = f"95 % CI {format_number(ratio.low)} to {format_number(ratio.high)}"
            if ratio.low > 1:
                band += ", significantly worse"
            elif ratio.high < 1:
                band += ", significantly better"
        else:
            band = "no CI"
        parts.append(
            f"{scheme} ×{format_number(ratio.mean)} ({band}; "
            f"{format_number(hi_stat.mean)} m → {format_number(lo_stat.mean)} m)"
        )
    sentences = []
    if parts:
        sentences.append(
            f"From the highest filter rate ({format_rate(high)}) to the lowest "
            f"({format_rate(low)}) the mean final error changes by a factor of: "
            f"{'; '.join(parts)}."
        )
    if constant:
        verb = "gives" if len(constant) == 1 else "give"
        sentences.append(
            f"{', '.join(constant)} {verb} identical results at every rate (the filter rate "
            "does not enter)."
        )
    return " ".join(sentences) or None


def _compass_sentence(rows: pd.DataFrame, rate: float) -> str | None:
    scored = rows[np.isfinite(rows["compass_precision_mean"].to_numpy(dtype=float))]
    if scored.empty:
        return None
    preferred = scored[scored["scheme"] == PAPER_SCHEME]
    pool = preferred if not preferred.empty else scored
    row = pool.iloc[int(np.argmin(np.abs(pool["filter_rate_hz"].to_numpy(dtype=float) - rate)))]
    accept = statistic(row, "compass_accept_rate")
    precision = statistic(row, "compass_precision")
    recall = statistic(row, "compass_recall")
    return (
        f"Compass gating `{row['gating']}` in {row['scheme']} at "
        f"{format_rate(float(row['filter_rate_hz']))} accepted {format_ci(accept, '%', 100)} "
        f"of the compass readings. Precision, the share of accepted readings that were "
        f"undisturbed: {format_ci(precision)}; recall, the share of undisturbed readings that "
        f"were accepted: {format_ci(recall)}."
    )


def paper_comparison(study_runs: pd.DataFrame) -> dict[str, Statistic] | None:
    """Mean |along| and |cross| final errors of indirect_feedback at 10 Hz, or None."""
    mask = (study_runs["scheme"] == PAPER_SCHEME) & np.isclose(
        study_runs["filter_rate_hz"].to_numpy(dtype=float), PAPER_RATE_HZ
    )
    chosen = study_runs[mask]
    if chosen.empty:
        return None
    return {
        "along": mean_confidence_interval(np.abs(chosen["final_err_along_m"].to_numpy())),
        "cross": mean_confidence_interval(np.abs(chosen["final_err_cross_m"].to_numpy())),
    }


def _versus(stat: Statistic, paper_m: float) -> str:
    if not stat.has_interval:
        return "larger than" if stat.mean > paper_m else "smaller than"
    if stat.low <= paper_m <= stat.high:
        return "consistent with"
    return "larger than" if stat.low > paper_m else "smaller than"


def _paper_sentence(study_runs: pd.DataFrame) -> str:
    """The comparison with the paper's end result; empty unless the study is its corridor run."""
    if "scenario" in study_runs and not (study_runs["scenario"] == PAPER_SCENARIO).all():
        return ""
    stats = paper_comparison(study_runs)
    reported = (
        "The paper reports for its indirect feedback filter a final position "
        f"{PAPER_CROSS_TRACK_M * 100:.0f} cm cross-track (Y) and "
        f"{PAPER_ALONG_TRACK_M * 100:.0f} cm along-track (X) from the desired end "
        "(one run of the real robot)."
    )
    if stats is None:
        return (
            f"{reported} This sweep has no {PAPER_SCHEME} job at {format_rate(PAPER_RATE_HZ)}, "
            "so there is no direct comparison."
        )
    cross, along = stats["cross"], stats["along"]
    return (
        f"{reported} Here {PAPER_SCHEME} at {format_rate(PAPER_RATE_HZ)} ends with mean "
        f"|cross-track| {format_ci(cross, 'cm', 100)} and mean |along-track| "
        f"{format_ci(along, 'cm', 100)} over {along.n} runs: the cross-track error is "
        f"{_versus(cross, PAPER_CROSS_TRACK_M)} the paper's 4 cm and the along-track error "
        f"{_versus(along, PAPER_ALONG_TRACK_M)} its 15 cm."
    )


def _cost_sentence(rows: pd.DataFrame) -> str | None:
    """Where the flop model and the measured CPU time disagree (:mod:`.cost_check`)."""
    check = cost_check(rows)
    if check is None:
        return None
    bad = check.disagreeing
    head = (
        f"Cost model check ({check.cpu} against the analytic flop count): one flop costs"
        f" {check.seconds_per_flop:.2g} s at the median over {len(check.rows)} configurations;"
        f" the model is within ×{DISAGREEMENT_FACTOR:g} of the measured time for"
        f" {len(check.rows) - len(bad)} of them"
    )
    if bad.empty:
        return head + "."
    parts = []
    for scheme, group in bad.groupby("scheme", sort=True):
        low, high = float(group["ratio"].min()), float(group["ratio"].max())
        low_text, high_text = format_number(low), format_number(high)
        ratio = low_text if low_text == high_text else f"{low_text}–{high_text}"
        rates = ", ".join(format_rate(float(r)) for r in sorted(group["filter_rate_hz"]))
        parts.append(f"{scheme} at {rates} (measured ×{ratio} the model)")
    why = []
    if (bad["ratio"] > 1).any():
        why.append(
            "measured above the model: a flop count does not see per-step interpreter overhead,"
            " which dominates where few flops are done per call"
        )
    if (bad["ratio"] < 1).any():
        why.append(
            "measured below the model: less time per counted flop (larger matrices run nearer"
            " BLAS speed, or the model counts work the code's structure skips)"
        )
    reason = "; ".join(why)
    return f"{head}; it disagrees for {'; '.join(parts)}. {reason[0].upper()}{reason[1:]}."


def _divergence_sentence(rows: pd.DataFrame) -> str | None:
    bad = rows[rows["diverged_fraction"] > 0]
    if bad.empty:
        return None
    items = [
        f"{r['scheme']} at {format_rate(float(r['filter_rate_hz']))} "
        f"({100 * float(r['diverged_fraction']):.0f} % of {int(r['n_runs'])} runs)"
        for _, r in bad.iterrows()
    ]
    return f"Diverged runs (included in the means): {', '.join(items)}."


def _verdict(best: Statistic, second: Statistic) -> str:
    if not (best.has_interval and second.has_interval):
        return "significance not assessable"
    return "significant" if best.high < second.low else "within the confidence intervals"


def _cross_study_paragraph(
    sweep: Sweep, summary: pd.DataFrame, figure_rates: dict[tuple[Any, ...], float]
) -> str | None:
    """Per scheme, the study (e.g. gating) with the lowest mean final error and the runner-up."""
    keys = sweep.study_keys
    studies = [(tuple(v), r) for v, r in summary.groupby(list(keys), sort=True, dropna=False)]
    if len(studies) < 2:
        return None
    vary = varying_study_keys(keys, [v for v, _ in studies])
    parts = []
    for scheme in sorted(summary["scheme"].unique()):
        ranked = []
        for values, rows in studies:
            at = nearest_rate_rows(rows[rows["scheme"] == scheme], figure_rates[values])
            if at.empty:
                continue
            stat = statistic(at.iloc[0], WINNER_METRIC)
            if math.isfinite(stat.mean):
                ranked.append((", ".join(f"{keys[i]} {values[i]}" for i in vary), stat))
        if len(ranked) < 2:
            continue
        ranked.sort(key=lambda item: item[1].mean)
        (best_name, best), (second_name, second) = ranked[:2]
        parts.append(
            f"{scheme} is most accurate with {best_name}, {format_ci(best, 'm')}, against "
            f"{format_ci(second, 'm')} with {second_name} ({_verdict(best, second)})"
        )
    if not parts:
        return None
    rates = sorted({figure_rates[v] for v, _ in studies})
    at_text = format_rate(rates[0]) if len(rates) == 1 else "each study's figure rate"
    varied = " and ".join(keys[i] for i in vary)
    return f"**Across {varied}** (mean final error at {at_text}): {'; '.join(parts)}."


def findings(
    sweep: Sweep, summary: pd.DataFrame, figure_rates: dict[tuple[Any, ...], float]
) -> list[str]:
    """Paragraphs of findings per study slice (scenario × sensors × gating): winners per rate,
    change with the rate, compass gating and divergence, comparison with the paper."""
    keys = sweep.study_keys
    paragraphs: list[str] = []
    studies = summary.groupby(list(keys), sort=True, dropna=False)
    several = studies.ngroups > 1
    cross = _cross_study_paragraph(sweep, summary, figure_rates)
    if cross:
        paragraphs.append(cross)
    for values, rows in studies:
        values = tuple(values)
        study_runs = _study_rows(sweep.runs, keys, values)
        compass = _compass_sentence(rows, figure_rates.get(values, PAPER_RATE_HZ))
        divergence = _divergence_sentence(rows)
        if not np.isfinite(study_runs[WINNER_METRIC].to_numpy(dtype=float)).any():
            groups = [UNSCORED_SENTENCE, divergence or ""]
        else:
            groups = _scored_groups(rows, study_runs, compass, divergence)
        texts = [g for g in groups if g]
        if several:
            texts[0] = f"**{study_label(keys, values)}.** {texts[0]}"
        paragraphs.extend(texts)
    return paragraphs


def _scored_groups(
    rows: pd.DataFrame, study_runs: pd.DataFrame, compass: str | None, divergence: str | None
) -> list[str | None]:
    return [
        " ".join(_winner_sentence(w) for w in winners(rows)),
        _rate_sentence(rows, study_runs),
        " ".join(text for text in (compass, divergence) if text),
        _paper_sentence(study_runs),
        _cost_sentence(rows),
    ]
