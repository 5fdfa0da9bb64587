"""The report's figures (matplotlib, Agg canvas, no pyplot state): one file per kind and study.

A *study* is one (scenario, sensors, gating[, backend]) slice of the sweep. When a sweep holds
several (a gating or sensor-grade study), ``accuracy_by_study`` compares them: final error and ATE
RMSE per scheme and study at the figure rate, grouped bars with 95 % CI. Per study:

* ``accuracy_vs_rate`` — mean final position error and ATE RMSE vs filter rate per scheme, 95 %
  CI error bars, log-x (docs/architecture.md §7);
* ``cost_vs_rate`` — CPU seconds and modelled flops per simulated second vs filter rate, log-log;
* ``trajectories`` — truth, each scheme's run-0 estimate at the figure rate and dead reckoning,
  plus the position error over time (Nasir & Roth 2012, Fig. 11). On a recorded log scored
  against a reference (series of :mod:`fusion_arch.metrics.reference_series`) it draws the
  reference in its own frame with each estimate moved onto it by its job's alignment
  (``metrics.align``), and the APE translation error at the reference stamps over time;
* ``heading_compass`` — heading integrated from the encoders and from the gyro, the fused
  estimate, the compass readings marked accepted/rejected (or undecided, for a scheme without
  filter updates), and the magnetic field strength (Fig. 9);
* ``angular_rate`` — yaw rate from the encoders and from the gyro (Fig. 10);
* ``parameter_convergence`` — mean ± standard deviation over runs of estimated − true sensor
  parameters vs time, from ``indirect_feedback``;
* ``nees`` — mean pose NEES over runs vs time with its two-sided 95 % χ² band
  (:func:`fusion_arch.filters.consistency.chi2_band` with 3 dof and K runs).

The *figure rate* of the time-series figures is the paper's 10 Hz if the study has it, else its
lowest rate. A figure whose data is missing is not drawn; :class:`Skipped` says why.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from fusion_arch.filters.consistency import chi2_band
from fusion_arch.nav.parameters import PARAMETER_NAMES
from fusion_arch.reporting.aggregate import (
    Job,
    Sweep,
    load_series,
    nearest_rate_rows,
    varying_study_keys,
)
from fusion_arch.reporting.cost_check import (
    DISAGREEMENT_FACTOR,
    CostCheck,
    cost_check,
    cpu_column,
)
from fusion_arch.reporting.findings import PAPER_SCHEME
from fusion_arch.reporting.text import format_rate, study_label

__all__ = ["FIGURE_KINDS", "Drawn", "FigureContext", "Skipped", "make_figures"]

#: Every figure kind, in report order.
FIGURE_KINDS: tuple[str, ...] = (
    "accuracy_by_study",
    "accuracy_vs_rate",
    "cost_vs_rate",
    "trajectories",
    "heading_compass",
    "angular_rate",
    "parameter_convergence",
    "nees",
)
FIGURES_DIR = "figures"
DPI = 110
LAYOUT = "constrained"

#: Display unit of each parameter: (label, factor from SI).
PARAMETER_DISPLAY: dict[str, tuple[str, float]] = {
    "s_left": ("%", 100.0),
    "s_right": ("%", 100.0),
    "s_track": ("%", 100.0),
    "s_gyro": ("%", 100.0),
    "b_gyro": ("deg/s", math.degrees(1.0)),
    "s_acc_x": ("%", 100.0),
    "b_acc_x": ("m/s²", 1.0),
    "s_acc_y": ("%", 100.0),
    "b_acc_y": ("m/s²", 1.0),
    "b_compass": ("deg", math.degrees(1.0)),
}


@dataclass(frozen=True)
class Drawn:
    """A figure written to ``path`` (relative to the report folder)."""

    kind: str
    study: str
    path: str
    title: str
    caption: str


@dataclass(frozen=True)
class Skipped:
    """A figure not drawn, and why."""

    kind: str
    study: str
    reason: str


class NoData(Exception):
    """Raised by a figure function when the data it needs is absent (message: why)."""


@dataclass
class FigureContext:
    """What a figure function sees: the study's rows and lazy access to job series."""

    sweep: Sweep
    summary: pd.DataFrame
    study: str
    rate: float
    series_cache: dict[str, dict[str, np.ndarray] | None]
    all_schemes: tuple[str, ...] = ()
    notes: list[str] | None = None

    def color(self, scheme_label: str) -> str:
        """The same colour for a scheme in every figure (tab10, schemes in sorted order)."""
        schemes = list(self.all_schemes) or sorted(self.sweep.runs["scheme"].unique())
        name = scheme_label.split(" / ")[0]
        index = schemes.index(name) if name in schemes else len(schemes)
        return f"C{index % 10}"

    def jobs(self) -> pd.DataFrame:
        """One row per job of the study: job, scheme, backend, filter_rate_hz."""
        runs = self.sweep.runs
        return runs.groupby("job", sort=False)[["scheme", "backend", "filter_rate_hz"]].first()

    def series(self, job: Job) -> dict[str, np.ndarray] | None:
        if job.name not in self.series_cache:
            self.series_cache[job.name] = load_series(job, self.notes)
        return self.series_cache[job.name]

    def pick(self, scheme: str | None, need: tuple[str, ...]) -> tuple[Job, dict[str, np.ndarray]]:
        """The job of ``scheme`` (any scheme if None) nearest the figure rate whose series has
        non-empty ``need`` arrays; raises :class:`NoData` if there is none."""
        jobs = self.jobs()
        if scheme is not None:
            jobs = jobs[jobs["scheme"] == scheme]
        if jobs.empty:
            raise NoData(f"no {scheme} job" if scheme else "no job")
        rates = jobs["filter_rate_hz"].to_numpy(dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            distance = np.abs(np.log(rates) - np.log(self.rate))
        order = np.argsort(np.nan_to_num(distance, nan=np.inf), kind="stable")
        for name in jobs.index[order]:
            job = self.sweep.job(str(name))
            data = self.series(job)
            if data is not None and all(k in data and np.size(data[k]) > 0 for k in need):
                return job, data
        what = f"{scheme} job" if scheme else "job"
        raise NoData(f"no {what} has series.npz with {', '.join(need)}")


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-")


def _new_figure(width: float = 8.0, height: float = 4.8, **kwargs: Any) -> Figure:
    figure = Figure(figsize=(width, height), layout=LAYOUT, **kwargs)
    FigureCanvasAgg(figure)
    return figure


def _scheme_rows(ctx: FigureContext) -> list[tuple[str, pd.DataFrame]]:
    keys = ["scheme", "backend"] if "backend" in ctx.summary.columns else ["scheme"]
    out = []
    for values, rows in ctx.summary.groupby(keys, sort=True):
        label = " / ".join(str(v) for v in (values if isinstance(values, tuple) else (values,)))
        out.append((label, rows.sort_values("filter_rate_hz")))
    return out


def _dodge(index: int, count: int) -> float:
    """Multiplicative x offset so error bars of schemes at the same rate do not overlap."""
    return float(1.0 + 0.04 * (index - (count - 1) / 2))


def _is_rate_independent(rows: pd.DataFrame, metric: str) -> bool:
    """Same mean and interval at two or more rates: a scheme the filter rate does not enter."""
    mean = rows[f"{metric}_mean"].to_numpy(dtype=float)
    half = rows[f"{metric}_ci95"].to_numpy(dtype=float)
    return (
        mean.size >= 2
        and bool(np.isfinite(mean).all())
        and float(np.ptp(mean)) == 0.0
        and np.array_equal(half, np.full_like(half, half[0]), equal_nan=True)
    )


def _reference_lines(
    ax: Axes, constant: list[tuple[str, float, float]], unit: str, ctx: FigureContext
) -> None:
    """Rate-independent schemes as labelled horizontal lines. The axis is extended to show them
    unless that would squeeze the other schemes more than twofold; those lines are then named
    in a note instead."""
    bottom, top = ax.get_ylim()
    shown = [mean for _, mean, _ in constant if mean <= 2 * top]
    top = max([top, *(1.05 * mean for mean in shown)])
    off_scale = []
    for scheme, mean, half in constant:
        interval = f" ± {half:.2g}" if np.isfinite(half) else ""
        ax.axhline(
            mean,
            ls="--",
            lw=1.2,
            color=ctx.color(scheme),
            label=f"{scheme}, rate-independent: {mean:.3g}{interval} {unit}",
        )
        if mean > top:
            off_scale.append(f"{scheme} {mean:.3g} {unit}")
    ax.set_ylim(bottom, top)
    if off_scale:
        ax.text(
            0.99,
            0.98,
            "above the axis: " + ", ".join(off_scale),
            transform=ax.transAxes,
            ha="right",
            va="top",
            fontsize="small",
            color="0.3",
        )


def _rate_axes(ax: Axes, metric: str, label: str, ctx: FigureContext, loglog: bool) -> bool:
    drawn = False
    groups = _scheme_rows(ctx)
    constant: list[tuple[str, float, float]] = []
    for i, (scheme, rows) in enumerate(groups):
        if not loglog and _is_rate_independent(rows, metric):
            first = rows.iloc[0]
            constant.append(
                (scheme, float(first[f"{metric}_mean"]), float(first[f"{metric}_ci95"]))
            )
            continue
        rate = rows["filter_rate_hz"].to_numpy(dtype=float)
        mean = rows[f"{metric}_mean"].to_numpy(dtype=float)
        half = np.nan_to_num(rows[f"{metric}_ci95"].to_numpy(dtype=float), nan=0.0)
        keep = np.isfinite(mean) & np.isfinite(rate) & (rate > 0)
        if loglog:
            keep &= mean > 0
        if not keep.any():
            continue
        lower = np.minimum(half[keep], mean[keep] * (1 - 1e-9)) if loglog else half[keep]
        ax.errorbar(
            rate[keep] * _dodge(i, len(groups)),
            mean[keep],
            yerr=np.vstack([lower, half[keep]]),
            marker="o",
            capsize=3,
            label=scheme,
            color=ctx.color(scheme),
        )
        drawn = True
    ax.set_xscale("log")
    if loglog:
        ax.set_yscale("log")
    if constant:
        if not drawn:  # nothing but references: let them set the scale
            values = [m + (h if np.isfinite(h) else 0.0) for _, m, h in constant]
            ax.set_ylim(0.0, 1.15 * max(values))
        _reference_lines(ax, constant, label.rsplit("[", 1)[-1].rstrip("]"), ctx)
        drawn = True
    ax.set_xlabel("filter rate [Hz]")
    ax.set_ylabel(label)
    ax.grid(True, which="both", alpha=0.3)
    return drawn


def _require_rates(ctx: FigureContext) -> None:
    rates = sorted(ctx.summary["filter_rate_hz"].dropna().unique())
    if len(rates) < 2:
        only = f" ({format_rate(float(rates[0]))})" if rates else ""
        raise NoData(f"only one filter rate{only} in this study; the tables hold its values")


def accuracy_vs_rate(ctx: FigureContext) -> tuple[Figure, str, str]:
    _require_rates(ctx)
    figure = _new_figure(10, 4.5)
    left, right = figure.subplots(1, 2)
    drawn = _rate_axes(left, "final_err_m", "final position error [m]", ctx, loglog=False)
    drawn |= _rate_axes(right, "ate_rmse_m", "ATE RMSE [m]", ctx, loglog=False)
    if not drawn:
        raise NoData("no finite final_err_m or ate_rmse_m")
    left.legend(fontsize="small")
    title = f"Accuracy vs filter rate — {ctx.study}"
    figure.suptitle(title)
    caption = (
        "Mean over the Monte Carlo runs with 95 % Student-t confidence intervals; schemes are "
        "offset slightly along x so their bars do not overlap. Schemes the filter rate does not "
        "enter (identical at every rate) are dashed reference lines."
    )
    return figure, title, caption


def cost_vs_rate(ctx: FigureContext) -> tuple[Figure, str, str]:
    _require_rates(ctx)
    figure = _new_figure(15, 4.5)
    left, right, check_ax = figure.subplots(1, 3)
    cpu = cpu_column(ctx.summary)
    drawn = _rate_axes(left, cpu, "CPU s per simulated s", ctx, loglog=True)
    drawn |= _rate_axes(right, "flops_per_sim_s", "flops per simulated s (model)", ctx, True)
    if not drawn:
        raise NoData(f"no positive {cpu} or flops_per_sim_s")
    check = cost_check(ctx.summary)
    if check is not None:
        _cost_check_axes(check_ax, check, ctx)
    else:
        check_ax.set_axis_off()
    for ax in (left, right, check_ax):
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize="small")
    title = f"Compute cost vs filter rate — {ctx.study}"
    figure.suptitle(title)
    measured = (
        "CPU time of one single-run job"
        if cpu == "cpu_s_per_sim_s"
        else "CPU time of a batched job per run (jobs of K > 1 runs have no single-run time)"
    )
    caption = (
        f"{measured} (time.process_time), error bars over jobs where a configuration ran more"
        " than once; flops from the analytic model of each scheme. Right: the model checked —"
        " measured CPU time against the flop count times one fitted cost per flop (median over"
        f" the configurations); outside the dotted lines (×{DISAGREEMENT_FACTOR:g}) the model"
        " disagrees with the measurement."
    )
    return figure, title, caption


def _cost_check_axes(ax, check: CostCheck, ctx: FigureContext) -> None:
    modelled = check.seconds_per_flop * check.rows["flops"]
    for scheme, rows in check.rows.groupby("scheme", sort=True):
        ax.loglog(
            check.seconds_per_flop * rows["flops"],
            rows["cpu_s"],
            "o",
            color=ctx.color(str(scheme)),
            label=str(scheme),
        )
    span = np.array([modelled.min(), modelled.max()]) * np.array([0.5, 2.0])
    ax.loglog(span, span, "k-", lw=0.8)
    for factor in (DISAGREEMENT_FACTOR, 1.0 / DISAGREEMENT_FACTOR):
        ax.loglog(span, factor * span, "k:", lw=0.8)
    ax.set_xlabel(f"model: flops × {check.seconds_per_flop:.2e} s per flop")
    ax.set_ylabel("measured CPU s per simulated s")
    ax.grid(True, which="both", alpha=0.3)


def _interp_truth(data: dict[str, np.ndarray], t: np.ndarray) -> np.ndarray:
    truth_t, truth = data["truth_t"], data["truth_pose"]
    return np.stack([np.interp(t, truth_t, truth[:, i]) for i in range(2)], axis=-1)


def trajectories(ctx: FigureContext) -> tuple[Figure, str, str]:
    try:
        truth_job, truth = ctx.pick(None, ("truth_t", "truth_pose"))
    except NoData:
        try:
            return reference_trajectories(ctx)
        except NoData:
            raise NoData(
                "no job has series.npz with truth_t, truth_pose or ref_t, ref_position"
            ) from None
    figure = _new_figure(10, 7.5)
    path_ax, err_ax = figure.subplots(2, 1, height_ratios=[3, 2])
    path_ax.plot(truth["truth_pose"][:, 0], truth["truth_pose"][:, 1], "k-", lw=2.0, label="truth")
    used: list[str] = []
    for scheme in sorted(ctx.jobs()["scheme"].unique()):
        try:
            job, data = ctx.pick(str(scheme), ("est_t", "est_pose", "truth_t", "truth_pose"))
        except NoData:
            continue
        rate = float(job.config.get("filter_rate_hz", math.nan))
        label = f"{scheme} ({format_rate(rate)})"
        pose = data["est_pose"]
        color = ctx.color(str(scheme))
        path_ax.plot(pose[:, 0], pose[:, 1], lw=1.2, color=color, label=label)
        error = np.hypot(*(pose[:, :2] - _interp_truth(data, data["est_t"])).T)
        err_ax.plot(data["est_t"], error, lw=1.2, color=color, label=label)
        used.append(label)
    if not used:
        raise NoData("no job has series.npz with est_t, est_pose and truth")
    dr = truth.get("dr_pose")
    has_dr_scheme = "dead_reckoning" in set(ctx.jobs()["scheme"])
    if not has_dr_scheme and dr is not None and np.size(dr) and np.isfinite(dr).any():
        path_ax.plot(dr[:, 0], dr[:, 1], color="0.5", ls="--", lw=1.2, label="dead reckoning")
        error = np.hypot(*(dr[:, :2] - _interp_truth(truth, truth["est_t"])).T)
        err_ax.plot(truth["est_t"], error, color="0.5", ls="--", lw=1.2, label="dead reckoning")
    path_ax.set_xlabel("x [m]")
    path_ax.set_ylabel("y [m]")
    path_ax.grid(True, alpha=0.3)
    path_ax.legend(fontsize="small")
    err_ax.set_xlabel("time [s]")
    err_ax.set_ylabel("position error [m]")
    err_ax.grid(True, alpha=0.3)
    title = f"Trajectories (run 0) — {ctx.study}"
    figure.suptitle(title)
    caption = (
        f"Run 0 of each scheme at {format_rate(ctx.rate)} (or the nearest rate it ran), the "
        f"truth and encoder-only dead reckoning with nominal parameters (both from "
        f"{truth_job.label()}); after Nasir & Roth (2012), Fig. 11. Bottom: distance from the "
        "truth over time."
    )
    return figure, title, caption


REFERENCE_NEED = ("ref_t", "ref_position", "est_aligned_pose", "ref_error_t", "ref_error_m")


def _text(data: dict[str, np.ndarray], key: str, default: str = "") -> str:
    return str(data[key]) if key in data and np.asarray(data[key]).ndim == 0 else default


def reference_trajectories(ctx: FigureContext) -> tuple[Figure, str, str]:
    """Trajectories over a recorded log's reference and the error against it over time."""
    _, ref = ctx.pick(None, REFERENCE_NEED)
    figure = _new_figure(10, 7.5)
    path_ax, err_ax = figure.subplots(2, 1, height_ratios=[3, 2])
    source = _text(ref, "ref_source", "reference")
    frame = _text(ref, "ref_frame", "external")
    path_ax.plot(
        ref["ref_position"][:, 0],
        ref["ref_position"][:, 1],
        "k.-",
        lw=1.5,
        ms=2.5,
        label=f"reference: {source}",
    )
    methods: set[str] = set()
    used = []
    for scheme in sorted(ctx.jobs()["scheme"].unique()):
        try:
            job, data = ctx.pick(str(scheme), REFERENCE_NEED)
        except NoData:
            continue
        pose = data["est_aligned_pose"]
        if not np.isfinite(pose).any():
            continue
        rate = float(job.config.get("filter_rate_hz", math.nan))
        label = f"{scheme} ({format_rate(rate)})"
        color = ctx.color(str(scheme))
        path_ax.plot(pose[:, 0], pose[:, 1], lw=1.2, color=color, label=label)
        err_ax.plot(data["ref_error_t"], data["ref_error_m"], lw=1.2, color=color, label=label)
        methods.add(_text(data, "alignment_method", "?"))
        used.append(label)
    if not used:
        raise NoData("no job has a scored estimate in series.npz")
    dr = ref.get("dr_aligned_pose")
    has_dr_scheme = "dead_reckoning" in set(ctx.jobs()["scheme"])
    if not has_dr_scheme and dr is not None and np.isfinite(dr).any() and "dr_error_t" in ref:
        path_ax.plot(dr[:, 0], dr[:, 1], color="0.5", ls="--", lw=1.2, label="dead reckoning")
        err_ax.plot(
            ref["dr_error_t"],
            ref["dr_error_m"],
            color="0.5",
            ls="--",
            lw=1.2,
            label="dead reckoning",
        )
    path_ax.set_aspect("equal", adjustable="datalim")
    path_ax.set_xlabel("x [m] (reference frame)")
    path_ax.set_ylabel("y [m] (reference frame)")
    path_ax.grid(True, alpha=0.3)
    path_ax.legend(fontsize="small")
    err_ax.set_xlabel("time [s]")
    err_ax.set_ylabel("position error against the reference [m]")
    err_ax.grid(True, alpha=0.3)
    method = ", ".join(sorted(methods))
    title = f"Trajectories over the reference (run 0) — {ctx.study}"
    figure.suptitle(title)
    how = {
        "se2": "moved onto it by the least-squares rotation and translation (Umeyama, as"
        " evo_ape --align)",
        "first_pose": "moved so that its first pose lies on the reference's (evo_ape --align_origin)",
        "none": "drawn as estimated (the reference is in the log's odometry frame)",
    }
    caption = (
        f"Run 0 of each scheme at {format_rate(ctx.rate)} (or the nearest rate it ran) over the "
        f"reference ({source}, {frame} frame), each estimate {how.get(method, 'aligned by ' + method)}; "
        "the same alignment as the job's ate_rmse_m. Bottom: the distance between the aligned "
        "estimate, interpolated at the reference stamps, and the reference (APE translation error)."
    )
    return figure, title, caption


def heading_compass(ctx: FigureContext) -> tuple[Figure, str, str]:
    need = ("nav_t", "heading_encoder", "heading_gyro", "compass_t", "compass_heading")
    job, data = ctx.pick(PAPER_SCHEME, need)
    figure = _new_figure(10, 5.5)
    ax = figure.subplots()
    nav_t = data["nav_t"]
    for key, rate, label in (
        ("heading_encoder", "rate_encoder", "wheel encoders"),
        ("heading_gyro", "rate_gyro", "gyroscope"),
    ):
        if rate not in data or np.isfinite(data[rate]).any():  # a sensor the log has
            ax.plot(nav_t, np.degrees(data[key]), label=label, lw=1.2)
    reference_t, reference = nav_t, data["heading_encoder"]
    if "est_pose" in data and np.size(data["est_pose"]):
        reference_t, reference = data["est_t"], np.unwrap(data["est_pose"][:, 2])
        ax.plot(reference_t, np.degrees(reference), "k--", lw=1.0, label=f"{PAPER_SCHEME}")
    compass_t = data["compass_t"]
    near = np.interp(compass_t, reference_t, reference)
    compass = data["compass_heading"]
    compass = compass + 2 * np.pi * np.round((near - compass) / (2 * np.pi))
    decisions = np.asarray(data.get("compass_accepted", np.zeros_like(compass_t)), dtype=float)
    undecided = ~np.isfinite(decisions)
    if undecided.any():
        ax.plot(
            compass_t[undecided],
            np.degrees(compass[undecided]),
            ".",
            ms=3,
            color="0.5",
            label="compass, no decision (scheme without updates)",
        )
    accepted = np.where(undecided, False, decisions > 0.5)
    rejected = ~undecided & ~accepted
    ax.plot(
        compass_t[accepted],
        np.degrees(compass[accepted]),
        "o",
        ms=3,
        color="tab:green",
        label="compass, accepted",
    )
    ax.plot(
        compass_t[rejected],
        np.degrees(compass[rejected]),
        "x",
        ms=4,
        color="tab:red",
        label="compass, rejected",
    )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("heading [deg]")
    ax.grid(True, alpha=0.3)
    strength = data.get("field_strength_T")
    if strength is not None and np.size(strength) and np.isfinite(strength).any():
        field_ax = ax.twinx()
        field_ax.plot(compass_t, strength * 1e6, color="0.4", lw=1.0, label="field strength")
        field_ax.set_ylabel("magnetic field strength [µT]")
    handles, labels = [], []
    for axes in figure.axes:
        more_handles, more_labels = axes.get_legend_handles_labels()
        handles += more_handles
        labels += more_labels
    figure.legend(handles, labels, loc="outside lower center", ncols=6, fontsize="small")
    title = f"Heading by sensor, compass acceptance — {ctx.study}"
    figure.suptitle(title)
    caption = (
        f"Run 0 of {job.label()}: heading integrated from the encoders alone and from the gyro "
        "alone (nominal parameters), the fused estimate, compass readings (accepted ○ / "
        "rejected ×, shifted by whole turns onto the estimate) and the magnetometer field "
        "strength; after Nasir & Roth (2012), Fig. 9."
    )
    return figure, title, caption


def _prefer_paper_scheme(ctx: FigureContext, need: tuple[str, ...]) -> tuple[Job, dict]:
    try:
        return ctx.pick(PAPER_SCHEME, need)
    except NoData:
        return ctx.pick(None, need)


def angular_rate(ctx: FigureContext) -> tuple[Figure, str, str]:
    job, data = _prefer_paper_scheme(ctx, ("nav_t", "rate_encoder", "rate_gyro"))
    figure = _new_figure(10, 4.5)
    ax = figure.subplots()
    ax.plot(data["nav_t"], np.degrees(data["rate_encoder"]), lw=1.0, label="wheel encoders")
    ax.plot(data["nav_t"], np.degrees(data["rate_gyro"]), lw=1.0, alpha=0.8, label="gyroscope")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("yaw rate [deg/s]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    title = f"Angular rate, encoders vs gyroscope — {ctx.study}"
    figure.suptitle(title)
    caption = (
        f"Run 0 of {job.label()}, nominal sensor parameters; after Nasir & Roth (2012), Fig. 10."
    )
    return figure, title, caption


def parameter_convergence(ctx: FigureContext) -> tuple[Figure, str, str]:
    job, data = ctx.pick(PAPER_SCHEME, ("update_t", "param_mean"))
    t, mean = data["update_t"], np.asarray(data["param_mean"], dtype=float)
    std = np.asarray(data.get("param_std_runs", np.full_like(mean, np.nan)), dtype=float)
    if mean.ndim != 2 or mean.shape[1] != len(PARAMETER_NAMES):
        raise NoData(f"param_mean has shape {mean.shape}, expected (U, {len(PARAMETER_NAMES)})")
    figure = _new_figure(13, 5.5)
    axes = figure.subplots(2, 5, sharex=True)
    for i, (name, ax) in enumerate(zip(PARAMETER_NAMES, axes.ravel(), strict=True)):
        unit, factor = PARAMETER_DISPLAY[name]
        m = mean[:, i] * factor
        ax.set_title(f"{name} [{unit}]", fontsize="medium")
        ax.axhline(0.0, color="k", lw=0.8)
        ax.grid(True, alpha=0.3)
        if not np.isfinite(m).any():
            ax.text(0.5, 0.5, "not estimated", ha="center", va="center", transform=ax.transAxes)
            continue
        ax.plot(t, m, lw=1.2)
        s = std[:, i] * factor
        if np.isfinite(s).any():
            ax.fill_between(t, m - s, m + s, alpha=0.3, lw=0)
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    title = f"Parameter convergence (estimated − true) — {ctx.study}"
    figure.suptitle(title)
    runs = int(np.asarray(data.get("nees_runs", np.nan)).item()) if "nees_runs" in data else None
    over = f" over {runs} runs" if runs else ""
    caption = (
        f"{job.label()}: mean ± one standard deviation{over} of the estimated minus the true "
        "sensor parameter after each filter update."
    )
    return figure, title, caption


def nees(ctx: FigureContext) -> tuple[Figure, str, str]:
    figure = _new_figure(10, 4.5)
    ax = figure.subplots()
    bands: set[int] = set()
    labels: list[str] = []
    for scheme in sorted(ctx.jobs()["scheme"].unique()):
        try:
            job, data = ctx.pick(str(scheme), ("update_t", "nees_mean"))
        except NoData:
            continue
        values = np.asarray(data["nees_mean"], dtype=float)
        keep = np.isfinite(values) & (values > 0)
        if not keep.any():
            continue
        rate = float(job.config.get("filter_rate_hz", math.nan))
        label = f"{scheme} ({format_rate(rate)})"
        ax.plot(
            data["update_t"][keep], values[keep], lw=1.0, color=ctx.color(str(scheme)), label=label
        )
        labels.append(label)
        runs = np.asarray(data.get("nees_runs", 0)).item()
        if math.isfinite(runs) and runs >= 1:
            bands.add(int(runs))
    if not labels:
        raise NoData("no job has a finite nees_mean")
    for runs in sorted(bands):
        low, high = chi2_band(3, runs)
        ax.axhspan(low, high, color="tab:green", alpha=0.15, label=f"95 % χ² band, K = {runs}")
    ax.axhline(3.0, color="k", lw=0.8, ls=":", label="expected (3 dof)")
    ax.set_yscale("log")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("mean pose NEES over runs")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    title = f"Pose NEES over time — {ctx.study}"
    figure.suptitle(title)
    caption = (
        "Mean over the Monte Carlo runs of the 3-dof pose NEES after each update; a consistent "
        "filter stays in the two-sided 95 % band of the average of K χ²(3) values "
        "(Bar-Shalom et al. 2001, §5.4)."
    )
    return figure, title, caption


def accuracy_by_study(
    sweep: Sweep, summary: pd.DataFrame, figure_rates: dict[tuple[Any, ...], float]
) -> tuple[Figure, str, str]:
    """Grouped bars: per study (x) and scheme (colour) the mean error at the figure rate."""
    keys = sweep.study_keys
    studies = [(tuple(v), rows) for v, rows in summary.groupby(list(keys), sort=True, dropna=False)]
    vary = varying_study_keys(keys, [v for v, _ in studies]) or list(range(len(keys)))
    schemes = sorted(summary["scheme"].unique())
    colors = {scheme: f"C{i % 10}" for i, scheme in enumerate(schemes)}
    figure = _new_figure(max(8.0, 1.6 * len(studies) + 4), 5.0)
    axes = figure.subplots(1, 2)
    width = 0.8 / max(len(schemes), 1)
    for ax, metric, label in zip(
        axes,
        ("final_err_m", "ate_rmse_m"),
        ("final position error [m]", "ATE RMSE [m]"),
        strict=True,
    ):
        for j, scheme in enumerate(schemes):
            x, height, error = [], [], []
            for i, (values, rows) in enumerate(studies):
                at = nearest_rate_rows(rows[rows["scheme"] == scheme], figure_rates[values])
                if at.empty or not np.isfinite(float(at.iloc[0][f"{metric}_mean"])):
                    continue
                x.append(i + (j - (len(schemes) - 1) / 2) * width)
                height.append(float(at.iloc[0][f"{metric}_mean"]))
                error.append(float(np.nan_to_num(at.iloc[0][f"{metric}_ci95"], nan=0.0)))
            if x:
                ax.bar(x, height, width, yerr=error, capsize=2, color=colors[scheme], label=scheme)
        ax.set_xticks(
            range(len(studies)),
            ["\n".join(str(values[i]) for i in vary) for values, _ in studies],
            fontsize="small",
        )
        ax.set_xlabel(" / ".join(keys[i] for i in vary))
        ax.set_ylabel(label)
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].legend(fontsize="small")
    rates = sorted({figure_rates[v] for v, _ in studies})
    at_text = format_rate(rates[0]) if len(rates) == 1 else "each study's figure rate"
    title = f"Accuracy across studies at {at_text}"
    figure.suptitle(title)
    caption = (
        "Mean over the Monte Carlo runs with 95 % Student-t confidence intervals, per study "
        f"({', '.join(keys[i] for i in vary)}) and scheme, at {at_text} (or the nearest rate "
        "the scheme ran)."
    )
    return figure, title, caption


FIGURE_FUNCTIONS: dict[str, Callable[[FigureContext], tuple[Figure, str, str]]] = {
    "accuracy_vs_rate": accuracy_vs_rate,
    "cost_vs_rate": cost_vs_rate,
    "trajectories": trajectories,
    "heading_compass": heading_compass,
    "angular_rate": angular_rate,
    "parameter_convergence": parameter_convergence,
    "nees": nees,
}


def _study_sweep(sweep: Sweep, keys: tuple[str, ...], values: tuple[Any, ...]) -> Sweep:
    mask = np.ones(len(sweep.runs), dtype=bool)
    for key, value in zip(keys, values, strict=True):
        mask &= (sweep.runs[key] == value).to_numpy()
    runs = sweep.runs[mask]
    names = set(runs["job"])
    jobs = [j for j in sweep.jobs if j.name in names]
    return Sweep(root=sweep.root, runs=runs, jobs=jobs, notes=[], multirun=sweep.multirun)


def make_figures(
    sweep: Sweep,
    summary: pd.DataFrame,
    out_dir: Path,
    figure_rates: dict[tuple[Any, ...], float],
    kinds: tuple[str, ...] = FIGURE_KINDS,
    notes: list[str] | None = None,
) -> tuple[list[Drawn], list[Skipped]]:
    """Draw every figure kind for every study into ``out_dir/figures/``; problems reading a
    job's series.npz are appended to ``notes``."""
    keys = sweep.study_keys
    studies = summary.groupby(list(keys), sort=True, dropna=False)
    several = studies.ngroups > 1
    (out_dir / FIGURES_DIR).mkdir(parents=True, exist_ok=True)
    cache: dict[str, dict[str, np.ndarray] | None] = {}
    drawn: list[Drawn] = []
    skipped: list[Skipped] = []
    if several and "accuracy_by_study" in kinds:
        figure, title, caption = accuracy_by_study(sweep, summary, figure_rates)
        relative = f"{FIGURES_DIR}/accuracy_by_study.png"
        figure.savefig(out_dir / relative, dpi=DPI, metadata={"Software": None})
        drawn.append(Drawn("accuracy_by_study", "all studies", relative, title, caption))
    for values, rows in studies:
        values = tuple(values)
        label = study_label(keys, values)
        ctx = FigureContext(
            sweep=_study_sweep(sweep, keys, values),
            summary=rows,
            study=label,
            rate=figure_rates[values],
            series_cache=cache,
            all_schemes=tuple(sorted(sweep.runs["scheme"].unique())),
            notes=notes,
        )
        suffix = f"--{_slug('-'.join(str(v) for v in values))}" if several else ""
        for kind in (k for k in kinds if k in FIGURE_FUNCTIONS):
            try:
                figure, title, caption = FIGURE_FUNCTIONS[kind](ctx)
            except NoData as exc:
                skipped.append(Skipped(kind, label, str(exc)))
                continue
            except (ValueError, IndexError, KeyError, TypeError) as exc:
                # series.npz arrays of unexpected shape: report it, keep the rest of the report
                reason = (
                    f"unexpected series data ({type(exc).__name__}: {' '.join(str(exc).split())})"
                )
                skipped.append(Skipped(kind, label, reason))
                continue
            relative = f"{FIGURES_DIR}/{kind}{suffix}.png"
            figure.savefig(out_dir / relative, dpi=DPI, metadata={"Software": None})
            drawn.append(Drawn(kind, label, relative, title, caption))
    return drawn, skipped
