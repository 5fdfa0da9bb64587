"""The metric registry: every column of the results table after the configuration keys, once.

Each :class:`Metric` says its column name, unit, labels (prose and table header), group, dtype and
how it is computed. The results table (:mod:`fusion_arch.metrics.table`, the runner), the results
schema check of the report and the report's tables and labels all read it; nothing else lists
metrics. Groups:

* ``accuracy`` — trajectory errors against truth (or a reference) at the estimate's times;
* ``consistency`` — NEES / NIS and the compass decisions scored against the disturbance flags;
* ``parameters`` — estimated minus true sensor parameters at the end of the run;
* ``status`` — divergence flag and reason, parameter estimates clipped onto their bounds;
* ``inputs`` — readings the plausibility step removed (:mod:`fusion_arch.plausibility`);
* ``cost`` — measured CPU time and the modelled flop count (one value per job, repeated per row).
"""

from __future__ import annotations

from dataclasses import dataclass

from fusion_arch.log import STREAM_COLUMNS
from fusion_arch.nav.parameters import PARAMETER_NAMES

__all__ = [
    "BOUND_METRICS",
    "COST_METRICS",
    "GROUPS",
    "METRICS",
    "PER_RUN_METRICS",
    "PLAUSIBILITY_METRICS",
    "SCORE_METRICS",
    "Metric",
    "metric",
    "metrics_in",
]

GROUPS = ("accuracy", "consistency", "parameters", "status", "inputs", "cost")


@dataclass(frozen=True)
class Metric:
    """One metric column: ``name`` [``unit``], ``label`` for prose, ``header`` for tables."""

    name: str
    unit: str
    label: str
    header: str
    group: str
    dtype: str  # "float64", "bool", "int64" or "string"
    computed: str

    def __post_init__(self) -> None:
        if self.group not in GROUPS:
            raise ValueError(f"metric {self.name}: group {self.group!r} not in {GROUPS}")
        if self.dtype not in ("float64", "bool", "int64", "string"):
            raise ValueError(f"metric {self.name}: dtype {self.dtype!r} unknown")


def _m(name: str, unit: str, label: str, header: str, group: str, computed: str) -> Metric:
    return Metric(name, unit, label, header, group, "float64", computed)


_SCORES: tuple[Metric, ...] = (
    _m(
        "final_err_m",
        "m",
        "final position error",
        "final error [m]",
        "accuracy",
        "‖p̂(t_end) − p(t_end)‖ at the estimate's last time",
    ),
    _m(
        "final_err_along_m",
        "m",
        "final along-track error",
        "along-track [m]",
        "accuracy",
        "final position error along the truth direction of travel at the end (signed)",
    ),
    _m(
        "final_err_cross_m",
        "m",
        "final cross-track error",
        "cross-track [m]",
        "accuracy",
        "final position error along the left normal of the direction of travel (signed)",
    ),
    _m(
        "ate_rmse_m",
        "m",
        "ATE RMSE",
        "ATE RMSE [m]",
        "accuracy",
        "RMSE of the position error over the estimate's times (evo APE translation, no alignment)",
    ),
    _m(
        "heading_rmse_deg",
        "deg",
        "heading RMSE",
        "heading RMSE [deg]",
        "accuracy",
        "RMSE of the wrapped heading error over the estimate's times",
    ),
    _m(
        "final_heading_err_deg",
        "deg",
        "final heading error",
        "final heading [deg]",
        "accuracy",
        "θ̂ − θ at the end, wrapped (signed)",
    ),
    _m(
        "drift_pct",
        "% of distance",
        "drift",
        "drift [%]",
        "accuracy",
        "100 · final position error / truth path length up to the end",
    ),
    _m(
        "rpe_trans_m_per_m",
        "m/m",
        "RPE translation",
        "RPE [m/m]",
        "accuracy",
        "RMSE of evo's RPE translation over consecutive 1 m segments, divided by 1 m",
    ),
    _m(
        "nees_pose_mean",
        "",
        "pose NEES",
        "pose NEES",
        "consistency",
        "mean over the updates of the pose NEES (3 dof); NaN without a covariance",
    ),
    _m(
        "nis_mean",
        "",
        "NIS / dof",
        "NIS/dof",
        "consistency",
        "mean over the updates of NIS divided by its degrees of freedom",
    ),
    *(
        _m(
            f"param_err_{name}",
            "",
            f"{name} error at the end",
            f"{name} error",
            "parameters",
            f"estimated minus true {name} at the last update (true: end of its drift track)",
        )
        for name in PARAMETER_NAMES
    ),
    _m(
        "compass_accept_rate",
        "",
        "compass accept rate",
        "compass accepted",
        "consistency",
        "accepted / available compass readings",
    ),
    _m(
        "compass_precision",
        "",
        "compass precision",
        "precision",
        "consistency",
        "accepted readings that were undisturbed / accepted readings (truth disturbance flags)",
    ),
    _m(
        "compass_recall",
        "",
        "compass recall",
        "recall",
        "consistency",
        "accepted undisturbed readings / undisturbed readings",
    ),
    Metric(
        "final_err_exceeds_limit",
        "",
        "final error beyond 10 % of the distance + 1 m",
        "beyond limit",
        "status",
        "bool",
        "final_err_m > 10 % of the distance travelled + 1 m (a large error, not divergence)",
    ),
    Metric(
        "diverged",
        "",
        "diverged",
        "diverged",
        "status",
        "bool",
        "filter divergence: any reason of fusion_arch.metrics.divergence holds",
    ),
    Metric(
        "diverged_reason",
        "",
        "divergence reason",
        "reason",
        "status",
        "string",
        "the divergence reasons joined by '; ' ('' when the run did not diverge)",
    ),
)

#: Parameter estimates the filtering loop clipped onto their physical bounds.
BOUND_METRICS: tuple[Metric, ...] = (
    Metric(
        "parameter_bound_hits",
        "clips",
        "parameter estimates clipped onto their physical bounds",
        "bound hits",
        "status",
        "int64",
        "per run: parameter estimates clipped onto filter.parameter_bounds, one per parameter and"
        " filter update (fusion_arch.nav.parameter_bounds); 0 for schemes without a filter",
    ),
)

#: Readings removed by the plausibility step, one column per stream.
PLAUSIBILITY_METRICS: tuple[Metric, ...] = tuple(
    Metric(
        f"implausible_{stream}",
        "readings",
        f"implausible {stream} readings",
        f"implausible {stream}",
        "inputs",
        "int64",
        f"{stream} readings of the run removed by the range, rate-of-change or stuck check",
    )
    for stream in STREAM_COLUMNS
)

COST_METRICS: tuple[Metric, ...] = (
    _m(
        "cpu_s_per_sim_s",
        "s per simulated s",
        "CPU time of one run (on-robot cost)",
        "CPU s per sim. s (K = 1)",
        "cost",
        "process time of the scheme call / log duration, only in a job of one run (K = 1);"
        " NaN in a job of K > 1 runs",
    ),
    _m(
        "batch_cpu_s_per_sim_s",
        "s per simulated s per run",
        "CPU time per Monte Carlo run in the batch",
        "batch CPU s per sim. s per run",
        "cost",
        "process time of the job's scheme calls / (K · log duration); the batched study cost",
    ),
    _m(
        "flops_per_sim_s",
        "per simulated s",
        "flops",
        "flops per sim. s",
        "cost",
        "analytic flop count of one run per simulated second (fusion_arch.metrics.cost)",
    ),
)

#: What compute_metrics / reference_metrics return, in results-table order.
SCORE_METRICS: tuple[Metric, ...] = _SCORES
#: Every metric that has one value per run (scores, status, plausibility counts).
PER_RUN_METRICS: tuple[Metric, ...] = (*_SCORES, *BOUND_METRICS, *PLAUSIBILITY_METRICS)
#: Every metric column of results.parquet, in order.
METRICS: tuple[Metric, ...] = (*PER_RUN_METRICS, *COST_METRICS)

_BY_NAME = {m.name: m for m in METRICS}
if len(_BY_NAME) != len(METRICS):  # pragma: no cover - a registry bug
    raise RuntimeError("duplicate metric names in the registry")


def metric(name: str) -> Metric:
    """The registered metric ``name`` (KeyError naming the known ones otherwise)."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise KeyError(f"no metric {name!r}; known: {', '.join(_BY_NAME)}") from None


def metrics_in(group: str) -> tuple[Metric, ...]:
    """The metrics of one group, in table order."""
    if group not in GROUPS:
        raise KeyError(f"no metric group {group!r}; known: {', '.join(GROUPS)}")
    return tuple(m for m in METRICS if m.group == group)
