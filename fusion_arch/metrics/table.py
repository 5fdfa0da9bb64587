"""Per-run metrics of one job: the score columns of the results table.

The columns, their units and definitions are registered in :mod:`fusion_arch.metrics.registry`;
this module computes them.

:func:`compute_metrics` is the only place, with the rest of :mod:`fusion_arch.metrics`, that reads
truth. Every metric is evaluated on the estimate's own time grid (truth via
:func:`~fusion_arch.truth_sampling.pose_at`); "the end" is the estimate's last time.

``diverged`` and ``diverged_reason`` follow the filter-divergence rule of
:mod:`fusion_arch.metrics.divergence` (non-finite pose, the scheme's own flags, NIS or NEES far
outside their bands over a window); ``final_err_exceeds_limit`` says only that the final error
exceeds 10 % of the distance travelled + 1 m (distance = truth path length up to the end).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from fusion_arch.estimate import Estimate
from fusion_arch.log import SensorLog, Truth
from fusion_arch.metrics.compass import compass_scores
from fusion_arch.metrics.consistency import finite_mean, nis_per_dof_mean, pose_nees
from fusion_arch.metrics.divergence import divergence, final_error_exceeds_limit
from fusion_arch.metrics.registry import SCORE_METRICS, metrics_in
from fusion_arch.metrics.trajectory import (
    ape_translation_rmse,
    end_direction,
    path_length,
    pose_errors,
    rpe_translation_rmse,
    split_along_cross,
)
from fusion_arch.nav.parameters import PARAMETER_NAMES
from fusion_arch.truth_sampling import pose_at

#: RPE segment length [m] (evo delta, delta_unit=m)
RPE_DELTA_M = 1.0

#: The trajectory metrics (the first columns of the table; the registry's accuracy group).
TRAJECTORY_COLUMNS: tuple[str, ...] = tuple(m.name for m in metrics_in("accuracy"))
#: The metric columns compute_metrics returns, in results-table order (from the registry).
METRIC_COLUMNS: tuple[str, ...] = tuple(m.name for m in SCORE_METRICS)
_COLUMN_DTYPES = {m.name: m.dtype for m in SCORE_METRICS}

__all__ = [
    "BOOLEAN_COLUMNS",
    "METRIC_COLUMNS",
    "RPE_DELTA_M",
    "compute_metrics",
    "true_parameters_at_end",
]
#: The metric columns that are bool (every other one but diverged_reason is float).
BOOLEAN_COLUMNS: tuple[str, ...] = tuple(m.name for m in SCORE_METRICS if m.dtype == "bool")


def true_parameters_at_end(truth: Truth, runs: int) -> np.ndarray:
    """(K, 10) true parameters at the end: the last value of a drift track, else the constant;
    NaN for a parameter the truth does not hold (its sensor is absent)."""
    out = np.full((runs, len(PARAMETER_NAMES)), np.nan)
    for i, name in enumerate(PARAMETER_NAMES):
        track = truth.sensor_parameter_tracks.get(name)
        if track is not None and np.shape(track)[-1] > 0:
            out[:, i] = np.asarray(track, dtype=np.float64)[:, -1]
        elif name in truth.sensor_parameters:
            out[:, i] = np.asarray(truth.sensor_parameters[name], dtype=np.float64)
    return out


def _check_inputs(log: SensorLog, estimate: Estimate) -> Truth:
    if log.truth is None:
        raise ValueError("compute_metrics needs a log with truth (simulated); this log has none")
    estimate.validate()
    if estimate.runs != log.runs:
        raise ValueError(f"estimate has {estimate.runs} runs but the log has K={log.runs}")
    if estimate.t.size == 0:
        raise ValueError("estimate has no poses (estimate.t is empty)")
    return log.truth


def _trajectory_columns(truth: Truth, estimate: Estimate) -> dict[str, np.ndarray]:
    k = estimate.runs
    truth_pose = pose_at(truth, estimate.t)  # (T, 3)
    finite = np.all(np.isfinite(estimate.pose), axis=(1, 2))
    cols = {name: np.full(k, np.nan) for name in TRAJECTORY_COLUMNS}
    t_end = float(estimate.t[-1])
    distance = path_length(truth, t_end)
    if finite.any():
        est = estimate.pose[finite]
        err = pose_errors(est, truth_pose[None])
        final = err[:, -1]
        final_norm = np.hypot(final[:, 0], final[:, 1])
        along, cross = split_along_cross(final[:, :2], end_direction(truth, t_end))
        cols["final_err_m"][finite] = final_norm
        cols["final_err_along_m"][finite] = along
        cols["final_err_cross_m"][finite] = cross
        cols["ate_rmse_m"][finite] = ape_translation_rmse(est, truth_pose[None])
        cols["heading_rmse_deg"][finite] = np.degrees(np.sqrt(np.mean(err[..., 2] ** 2, axis=1)))
        cols["final_heading_err_deg"][finite] = np.degrees(final[:, 2])
        if distance > 0:
            cols["drift_pct"][finite] = 100.0 * final_norm / distance
        cols["rpe_trans_m_per_m"][finite] = [
            rpe_translation_rmse(p, truth_pose, RPE_DELTA_M) / RPE_DELTA_M for p in est
        ]
    cols["_finite"] = finite
    cols["_distance"] = np.full(k, distance)
    return cols


def compute_metrics(
    log: SensorLog, estimate: Estimate, nees: np.ndarray | None = None
) -> pd.DataFrame:
    """One row per run (index 0..K−1), the columns :data:`METRIC_COLUMNS` (:mod:`.registry`).

    ``final_heading_err_deg`` is signed (θ̂ − θ, wrapped); ``final_err_along_m`` /
    ``final_err_cross_m`` are signed along the truth direction of travel at the end and its left
    normal; ``rpe_trans_m_per_m`` is the RMSE of evo's RPE translation errors over consecutive
    1 m segments, divided by 1 m; ``nees_pose_mean`` is NaN for schemes without a covariance.
    ``nees``: the (K, U) pose NEES of :func:`~fusion_arch.metrics.consistency.pose_nees` if the
    caller has it already (it is the costly part: an eigen-decomposition per update and run).
    """
    truth = _check_inputs(log, estimate)
    k = estimate.runs
    cols = _trajectory_columns(truth, estimate)
    cols.pop("_finite")
    distance = float(cols.pop("_distance")[0])
    if nees is None:
        _, nees = pose_nees(log, estimate)
    cols["nees_pose_mean"] = finite_mean(nees, axis=1) if nees.size else np.full(k, np.nan)
    cols["nis_mean"] = nis_per_dof_mean(estimate)
    if estimate.update_t.size:
        param_err = estimate.parameters[:, -1] - true_parameters_at_end(truth, k)
    else:
        param_err = np.full((k, len(PARAMETER_NAMES)), np.nan)
    for i, name in enumerate(PARAMETER_NAMES):
        cols[f"param_err_{name}"] = param_err[:, i]
    scores = compass_scores(log, estimate)
    cols["compass_accept_rate"] = scores.accept_rate
    cols["compass_precision"] = scores.precision
    cols["compass_recall"] = scores.recall
    cols["final_err_exceeds_limit"] = final_error_exceeds_limit(cols["final_err_m"], distance)
    diverged, reasons = divergence(estimate, nees)
    cols["diverged"] = diverged
    cols["diverged_reason"] = np.array(reasons, dtype=object)
    frame = pd.DataFrame({name: cols[name] for name in METRIC_COLUMNS})
    float_columns = [c for c in METRIC_COLUMNS if _COLUMN_DTYPES[c] == "float64"]
    return frame.astype({c: np.float64 for c in float_columns})
