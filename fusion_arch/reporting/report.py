"""Build a sweep report: summary.csv, figures/*.png, index.md and a self-contained index.html.

matplotlib and scipy are imported only once there is something to draw or compute, so that a
wrong path or argument is answered without their import time.

:func:`build_report` is the whole pipeline as a plain function (the CLI in
:mod:`fusion_arch.reporting.cli` only parses arguments and prints); every user error raises
:class:`~fusion_arch.reporting.aggregate.ReportError` with a one-line message.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from fusion_arch.metrics.registry import metrics_in
from fusion_arch.reporting.aggregate import (
    SERIES_FILE,
    ReportError,
    Sweep,
    load_sweep,
    statistic,
    summarize,
)
from fusion_arch.reporting.findings import (
    PAPER_ALONG_TRACK_M,
    PAPER_CROSS_TRACK_M,
    PAPER_RATE_HZ,
    PAPER_SCHEME,
    choose_rate,
    findings,
    paper_comparison,
)
from fusion_arch.reporting.render import (
    Bullets,
    Document,
    FigureBlock,
    Heading,
    Paragraph,
    Table,
    render_html,
    render_markdown,
)
from fusion_arch.reporting.text import (
    format_mean_ci,
    format_number,
    format_rate,
    study_label,
)

if TYPE_CHECKING:
    from fusion_arch.reporting.figures import Drawn, Skipped

__all__ = ["ReportResult", "build_report", "load_benchmarks"]

#: (column, table header) of the report's tables, from the metric registry.
ACCURACY_COLUMNS: tuple[tuple[str, str], ...] = tuple(
    (m.name, m.header) for m in metrics_in("accuracy")
)
CONSISTENCY_COLUMNS: tuple[tuple[str, str], ...] = tuple(
    (m.name, m.header) for m in metrics_in("consistency")
)
COST_COLUMNS: tuple[tuple[str, str], ...] = tuple((m.name, m.header) for m in metrics_in("cost"))


@dataclass(frozen=True)
class ReportResult:
    """What :func:`build_report` wrote."""

    out_dir: Path
    markdown: Path
    html: Path
    summary_csv: Path
    figures: list[Drawn]
    skipped: list[Skipped]
    notes: list[str]
    #: what --strict fails on: an incomplete sweep, unreadable or mistyped results
    problems: list[str]


# --- benchmarks ---------------------------------------------------------------------------


def load_benchmarks(path: str | Path) -> list[dict[str, Any]]:
    """The ``benchmarks`` entries of a pytest-benchmark JSON file (``--benchmark-json``)."""
    file = Path(path)
    if not file.is_file():
        raise ReportError(f"--benchmark-json {file}: no such file")
    try:
        data = json.loads(file.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ReportError(f"--benchmark-json {file}: not valid JSON ({exc})") from exc
    entries = data.get("benchmarks") if isinstance(data, dict) else None
    if not isinstance(entries, list) or not all(
        isinstance(e, dict) and isinstance(e.get("stats"), dict) for e in entries
    ):
        raise ReportError(
            f"--benchmark-json {file}: not a pytest-benchmark file (expected a 'benchmarks' "
            "list whose entries have 'stats'; write one with pytest --benchmark-json FILE)"
        )
    return entries


def _seconds(value: Any) -> str:
    try:
        seconds = float(value)
    except (TypeError, ValueError):
        return "n/a"
    if not math.isfinite(seconds):
        return "n/a"
    for unit, factor in (("s", 1.0), ("ms", 1e3), ("µs", 1e6)):
        if abs(seconds) * factor >= 1:
            return f"{format_number(seconds * factor)} {unit}"
    return f"{format_number(seconds * 1e9)} ns"


def _benchmark_table(entries: list[dict[str, Any]]) -> Table:
    rows = []
    for entry in entries:
        extra = entry.get("extra_info") or {}
        extra_text = ", ".join(f"{k}={v}" for k, v in sorted(extra.items())) if extra else ""
        rows.append(
            [
                f"`{entry.get('fullname') or entry.get('name', '?')}`",
                extra_text,
                _seconds(entry["stats"].get("mean")),
                _seconds(entry["stats"].get("stddev")),
            ]
        )
    return Table(["benchmark", "extra_info", "mean", "stddev"], rows, align_right_from=2)


# --- tables -------------------------------------------------------------------------------


def _scheme_cell(row: pd.Series) -> str:
    return f"{row['scheme']} ({row['backend']})" if "backend" in row.index else str(row["scheme"])


def _metric_table(
    rows: pd.DataFrame,
    columns: Sequence[tuple[str, str]],
    caption: str,
    with_runs: bool = True,
    extra: Callable[[pd.Series], list[str]] | None = None,
    extra_header: Sequence[str] = (),
) -> Table:
    header = ["scheme", "rate [Hz]"] + (["runs"] if with_runs else [])
    header += [label for _, label in columns] + list(extra_header)
    body = []
    for _, row in rows.sort_values(["scheme", "filter_rate_hz"]).iterrows():
        cells = [_scheme_cell(row), format_number(row["filter_rate_hz"], 4)]
        if with_runs:
            cells.append(str(int(row["n_runs"])))
        cells += [format_mean_ci(statistic(row, metric)) for metric, _ in columns]
        if extra is not None:
            cells += extra(row)
        body.append(cells)
    return Table(header, body, caption=caption, align_right_from=1)


def _status_cells(row: pd.Series) -> list[str]:
    """Diverged fraction, and the mean number of parameter estimates clipped onto their bounds."""
    return [
        f"{100 * float(row['diverged_fraction']):.0f} %",
        format_number(row.get("parameter_bound_hits_mean", math.nan)),
    ]


def _paper_table(sweep: Sweep) -> Table | None:
    rows = []
    for values, study_runs in sweep.runs.groupby(list(sweep.study_keys), sort=True):
        stats = paper_comparison(study_runs)
        if stats is None:
            continue
        values = values if isinstance(values, tuple) else (values,)
        rows.append(
            [
                study_label(sweep.study_keys, values),
                str(stats["cross"].n),
                format_mean_ci(stats["cross"], 100.0),
                f"{PAPER_CROSS_TRACK_M * 100:.0f}",
                format_mean_ci(stats["along"], 100.0),
                f"{PAPER_ALONG_TRACK_M * 100:.0f}",
            ]
        )
    if not rows:
        return None
    header = [
        "study",
        "runs",
        "|cross-track| [cm]",
        "paper Y [cm]",
        "|along-track| [cm]",
        "paper X [cm]",
    ]
    caption = (
        f"{PAPER_SCHEME} at {format_rate(PAPER_RATE_HZ)}: mean absolute final error ± 95 % CI, "
        "beside the paper's measured end position (Nasir & Roth 2012, §5)."
    )
    return Table(header, rows, caption=caption, align_right_from=1)


# --- configuration ------------------------------------------------------------------------


def _distinct(values: Any) -> str:
    items = {v.item() if hasattr(v, "item") else v for v in values if v is not None}
    numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in items)
    ordered = sorted(items) if numeric else sorted(items, key=str)
    return ", ".join(format_number(v, 4) if isinstance(v, float) else str(v) for v in ordered)


def _configuration(sweep: Sweep) -> list[str]:
    runs = sweep.runs
    per_job = sorted({j.runs for j in sweep.jobs})
    coverage = sweep.coverage() if sweep.complete else f"**incomplete: {sweep.coverage()}**"
    items = [
        f"Sweep folder: `{sweep.root}`",
        f"Jobs: {coverage}, Monte Carlo runs: {len(runs)} in total ({_distinct(per_job)} per job)",
    ]
    for key in (
        "scheme",
        "scenario",
        "sensors",
        "gating",
        "faults",
        "plausibility",
        "filter_rate_hz",
        "backend",
        "seed",
    ):
        if key in runs:
            values = runs[key].dropna().unique().tolist()
            items.append(f"{key}: {_distinct(values)}")
    overrides = _multirun_overrides(sweep)
    if overrides:
        items.append("Hydra overrides: " + " ".join(f"`{o}`" for o in overrides))
    metas = [j.meta for j in sweep.jobs if j.meta]
    if not metas:
        items.append("No meta.json in any job: versions and git revision unknown.")
        return items
    revisions = sorted({str(m.get("git_revision") or "unknown") for m in metas})
    items.append(f"git revision: {', '.join(f'`{r}`' for r in revisions)}")
    versions = metas[0].get("versions") or {}
    if isinstance(versions, dict) and versions:
        items.append("Versions: " + ", ".join(f"{k} {v}" for k, v in versions.items()))
    if any((m.get("versions") or {}) != versions for m in metas):
        items.append("Note: the jobs report different package versions.")
    created = sorted(str(m["created_utc"]) for m in metas if m.get("created_utc"))
    if created:
        span = created[0] if created[0] == created[-1] else f"{created[0]} to {created[-1]}"
        items.append(f"Created (UTC): {span}")
    total = [_job_seconds(m.get("timings")) for m in metas]
    if any(t > 0 for t in total):
        items.append(f"Job time: {format_number(sum(total))} s in total (from meta.json timings)")
    schemas = sorted({str(m.get("schema")) for m in metas})
    items.append(f"Results schema: {', '.join(schemas)}")
    return items


def _job_seconds(timings: Any) -> float:
    """``total_s`` of a job's timings, else the sum of its top-level ``*_s`` phases."""
    if not isinstance(timings, dict):
        return 0.0
    if isinstance(timings.get("total_s"), int | float):
        return float(timings["total_s"])
    return float(
        sum(v for k, v in timings.items() if k.endswith("_s") and isinstance(v, int | float))
    )


def _multirun_overrides(sweep: Sweep) -> list[str]:
    multirun = sweep.multirun or {}
    hydra_cfg = multirun.get("hydra") if isinstance(multirun, dict) else None
    overrides = (hydra_cfg or {}).get("overrides") if isinstance(hydra_cfg, dict) else None
    task = overrides.get("task") if isinstance(overrides, dict) else None
    return [str(o) for o in task] if isinstance(task, list) else []


# --- the report ---------------------------------------------------------------------------


def _figure_rates(sweep: Sweep, summary: pd.DataFrame, requested: float | None) -> dict:
    rates: dict[tuple[Any, ...], float] = {}
    for values, rows in summary.groupby(list(sweep.study_keys), sort=True, dropna=False):
        values = values if isinstance(values, tuple) else (values,)
        rates[tuple(values)] = choose_rate(rows["filter_rate_hz"].tolist(), requested)
    return rates


def _series_notes(sweep: Sweep) -> list[str]:
    return [
        f"{job.label()} has no {SERIES_FILE}; it is in the tables but not in the "
        "time-series figures."
        for job in sweep.jobs
        if job.series_path is None
    ]


def _document(
    title: str,
    sweep: Sweep,
    summary: pd.DataFrame,
    figure_rates: dict,
    drawn: list[Drawn],
    skipped: list[Skipped],
    benchmarks: list[dict[str, Any]] | None,
    notes: list[str],
) -> Document:
    doc = Document(title)
    if not sweep.complete:
        doc.add(
            Paragraph(
                f"**Incomplete sweep: {sweep.coverage()}.** The tables and findings cover only"
                " the jobs that have results; the missing ones are listed under Notes."
            )
        )
    doc.add(Heading(2, "Configuration"), Bullets(_configuration(sweep)))
    doc.add(
        Heading(2, "Findings"),
        Paragraph(
            "Generated from the data. Means are over the Monte Carlo runs (diverged runs "
            "included) with 95 % Student-t confidence intervals; a difference is called "
            "significant when the two intervals do not overlap."
        ),
    )
    doc.add(*(Paragraph(p) for p in findings(sweep, summary, figure_rates)))
    doc.add(Heading(2, "Results"))
    several = len(figure_rates) > 1
    for values, rows in summary.groupby(list(sweep.study_keys), sort=True, dropna=False):
        values = values if isinstance(values, tuple) else (values,)
        label = study_label(sweep.study_keys, values)
        if several:
            doc.add(Heading(3, label))
        doc.add(
            _metric_table(rows, ACCURACY_COLUMNS, f"Accuracy (mean ± 95 % CI) — {label}"),
            _metric_table(
                rows,
                CONSISTENCY_COLUMNS,
                f"Consistency and compass gating — {label}",
                with_runs=False,
                extra=_status_cells,
                extra_header=["diverged", "bound hits per run"],
            ),
            _metric_table(
                rows, COST_COLUMNS, f"Compute cost (over jobs) — {label}", with_runs=False
            ),
        )
    paper = _paper_table(sweep)
    doc.add(Heading(2, "Comparison with the paper"))
    if paper is not None:
        doc.add(paper)
    else:
        doc.add(Paragraph(f"No {PAPER_SCHEME} job at {format_rate(PAPER_RATE_HZ)} in this sweep."))
    if benchmarks is not None:
        doc.add(Heading(2, "Measured cost (pytest-benchmark)"), _benchmark_table(benchmarks))
    doc.add(Heading(2, "Figures"))
    for figure in drawn:
        doc.add(FigureBlock(figure.path, figure.title, figure.caption))
    if skipped:
        doc.add(
            Paragraph("Figures not drawn:"),
            Bullets([f"{s.kind} ({s.study}): {s.reason}" for s in skipped]),
        )
    if notes:
        doc.add(Heading(2, "Notes"), Bullets(notes))
    return doc


def _remove_stale_figures(out: Path, drawn: Sequence[Drawn]) -> list[str]:
    """Delete the figures in ``out``/figures that this report did not draw (an earlier report's,
    into the same folder, for other studies); only PNGs named as a report names its figures
    (``<kind>.png``, ``<kind>--<study>.png``). The names removed, sorted."""
    from fusion_arch.reporting.figures import FIGURE_KINDS, FIGURES_DIR

    kept = {Path(f.path).name for f in drawn}
    stale = sorted(
        p.name
        for p in (out / FIGURES_DIR).glob("*.png")
        if p.name not in kept and p.stem.split("--", 1)[0] in FIGURE_KINDS
    )
    for name in stale:
        (out / FIGURES_DIR / name).unlink()
    return stale


def build_report(
    sweep_dir: str | Path,
    out_dir: str | Path,
    *,
    benchmark_json: str | Path | None = None,
    title: str | None = None,
    figure_rate_hz: float | None = None,
    progress: Callable[[str], None] = lambda _: None,
    warn: Callable[[str], None] = lambda _: None,
) -> ReportResult:
    """Aggregate ``sweep_dir`` and write the report into ``out_dir`` (created if needed)."""
    benchmarks = load_benchmarks(benchmark_json) if benchmark_json is not None else None
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ReportError(f"--out {out} exists and is not a folder")
    sweep = load_sweep(sweep_dir)
    if figure_rate_hz is not None:
        rates = sorted(sweep.runs["filter_rate_hz"].dropna().unique())
        if not any(math.isclose(figure_rate_hz, r) for r in rates):
            raise ReportError(
                f"--rate {figure_rate_hz:g} is not a rate of this sweep; allowed: "
                + ", ".join(format_number(r, 4) for r in rates)
            )
    progress(f"read {sweep.coverage()} ({len(sweep.runs)} runs) from {sweep.root}")
    for problem in sweep.problems:
        warn(problem)
    summary = summarize(sweep)
    out.mkdir(parents=True, exist_ok=True)
    summary_csv = out / "summary.csv"
    summary.to_csv(summary_csv, index=False)
    progress(f"summary: {len(summary)} configurations -> {summary_csv}")
    figure_rates = _figure_rates(sweep, summary, figure_rate_hz)
    from fusion_arch.reporting.figures import make_figures  # matplotlib: only when drawing

    notes = [*sweep.notes, *_series_notes(sweep)]
    drawn, skipped = make_figures(sweep, summary, out, figure_rates, notes=notes)
    progress(f"figures: {len(drawn)} drawn, {len(skipped)} skipped -> {out / 'figures'}")
    stale = _remove_stale_figures(out, drawn)
    if stale:
        progress(f"figures: removed {len(stale)} left from an earlier report: {', '.join(stale)}")
    doc = _document(
        title or f"fusion_arch sweep report: {sweep.root.name}",
        sweep,
        summary,
        figure_rates,
        drawn,
        skipped,
        benchmarks,
        notes,
    )
    markdown, html_path = out / "index.md", out / "index.html"
    markdown.write_text(render_markdown(doc), encoding="utf-8")
    html_path.write_text(render_html(doc, out), encoding="utf-8")
    progress(f"report: {markdown}, {html_path}")
    return ReportResult(
        out, markdown, html_path, summary_csv, drawn, skipped, notes, list(sweep.problems)
    )
