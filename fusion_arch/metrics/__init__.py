"""Metrics of an Estimate against the truth of its SensorLog (columns: :mod:`.registry`).

The only code downstream of the SensorLog that reads truth.

* :mod:`.trajectory` — APE / RPE translation (evo's definitions), heading errors, final error
  along / across the direction of travel.
* :mod:`.consistency` — pose NEES with its χ² band, NIS per degree of freedom.
* :mod:`.compass` — accept rate, precision and recall of the compass decisions.
* :mod:`.cost` — analytic flop count per simulated second (a model, not a measurement).
* :mod:`.table` — :func:`compute_metrics`, the per-run metric columns of the results table.
* :mod:`.series` — :func:`job_series`, the arrays of ``series.npz``.
"""

from fusion_arch.metrics.compass import CompassScores, compass_scores
from fusion_arch.metrics.consistency import nees_band, nis_per_dof_mean, pose_nees
from fusion_arch.metrics.cost import flops_per_sim_s, scheme_flops
from fusion_arch.metrics.series import SERIES_KEYS, job_series
from fusion_arch.metrics.table import METRIC_COLUMNS, compute_metrics
from fusion_arch.metrics.trajectory import (
    ape_translation_rmse,
    path_pairs,
    rpe_translation_errors,
    rpe_translation_rmse,
)

__all__ = [
    "METRIC_COLUMNS",
    "SERIES_KEYS",
    "CompassScores",
    "ape_translation_rmse",
    "compass_scores",
    "compute_metrics",
    "flops_per_sim_s",
    "job_series",
    "nees_band",
    "nis_per_dof_mean",
    "path_pairs",
    "pose_nees",
    "rpe_translation_errors",
    "rpe_translation_rmse",
    "scheme_flops",
]
