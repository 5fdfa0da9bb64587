"""Time series of a job on a recorded log with a reference: ``series.npz`` for the report.

The counterpart of :func:`fusion_arch.metrics.series.job_series` (which needs simulated truth)
for a log scored against a :class:`~fusion_arch.log.Reference` by
:func:`fusion_arch.metrics.reference.score_against_reference`. Run 0; arrays float64 unless said:

* ``est_t`` (T,), ``est_pose`` (T, 3): the estimate in the log's odometry frame;
* ``nav_t``, ``heading_encoder``, ``heading_gyro``, ``rate_encoder``, ``rate_gyro``,
  ``dr_pose``: headings integrated from each sensor alone, yaw rates and dead reckoning, as in
  :func:`~fusion_arch.metrics.series.navigation_series`;
* ``compass_t``, ``compass_heading``, ``compass_accepted``, ``field_strength_T``: the compass
  stream (an AHRS yaw for ``compass_from_imu_orientation``) and the scheme's decisions, as in
  :func:`~fusion_arch.metrics.series.compass_series` — except that a scheme that made no
  filter update (a baseline) decided nothing: ``compass_accepted`` is NaN there;
* ``ref_t`` (R,), ``ref_position`` (R, 2): the reference in its own frame, decimated to at most
  ``decimate_hz`` (first sample of every bin plus the last); ``ref_source``, ``ref_frame``
  (unicode scalars);
* ``est_aligned_pose`` (T, 3): the estimate moved onto the reference by the job's alignment
  (NaN if run 0 could not be scored); ``ref_error_t`` (N,), ``ref_error_m`` (N,): the APE
  translation error [m] at each associated reference stamp (what ``ate_rmse_m`` averages);
* ``dr_aligned_pose`` (T, 3), ``dr_error_t``, ``dr_error_m``: the same for dead reckoning,
  aligned on its own by the job's method (the trajectory figure draws it when the sweep has no
  ``dead_reckoning`` job);
* ``alignment_method`` (unicode scalar), ``alignment_rotation_rad`` (), ``alignment_translation_m``
  (2,): the job's alignment of run 0 (NaN when there is none).
"""

from __future__ import annotations

import numpy as np

from fusion_arch.estimate import Estimate
from fusion_arch.log import SensorLog
from fusion_arch.metrics.alignment import AlignmentError, align_to_reference
from fusion_arch.metrics.association import associate
from fusion_arch.metrics.reference import ReferenceScores
from fusion_arch.metrics.series import (
    ESTIMATE_SENSOR_KEYS,
    compass_series,
    decimation_indices,
    navigation_series,
)

__all__ = ["REFERENCE_SERIES_KEYS", "reference_series"]

#: The keys of series.npz for a job scored against a reference.
REFERENCE_SERIES_KEYS: tuple[str, ...] = (
    *ESTIMATE_SENSOR_KEYS,
    "ref_t",
    "ref_position",
    "ref_source",
    "ref_frame",
    "est_aligned_pose",
    "ref_error_t",
    "ref_error_m",
    "dr_aligned_pose",
    "dr_error_t",
    "dr_error_m",
    "alignment_method",
    "alignment_rotation_rad",
    "alignment_translation_m",
)
_TEXT_KEYS = ("ref_source", "ref_frame", "alignment_method")


def _aligned_errors(
    log: SensorLog, est_t: np.ndarray, pose: np.ndarray, method: str
) -> dict[str, np.ndarray]:
    """Dead reckoning ``pose`` (T, 3) aligned by ``method`` on its own pairs, the pair times and
    its errors; NaN (and no pairs) if the alignment is impossible."""
    pairs = associate(log.reference.for_run(0), est_t, pose)
    try:
        alignment = align_to_reference(
            method, pairs.estimate_pose, pairs.reference_position, pairs.reference_heading
        )
    except AlignmentError:
        return {
            "dr_aligned_pose": np.full(pose.shape, np.nan),
            "dr_error_t": np.zeros(0),
            "dr_error_m": np.zeros(0),
        }
    aligned = alignment.apply(pairs.estimate_pose)
    return {
        "dr_aligned_pose": alignment.apply(pose),
        "dr_error_t": pairs.t.copy(),
        "dr_error_m": np.linalg.norm(aligned[:, :2] - pairs.reference_position, axis=1),
    }


def reference_series(
    log: SensorLog, estimate: Estimate, scores: ReferenceScores, decimate_hz: float = 20.0
) -> dict[str, np.ndarray] | None:
    """The arrays of ``series.npz`` (keys :data:`REFERENCE_SERIES_KEYS`), or None without a
    reference."""
    if log.reference is None:
        return None
    reference = log.reference.for_run(0)
    if estimate.runs != log.runs:
        raise ValueError(f"estimate has {estimate.runs} runs but the log has K={log.runs}")
    est_t = np.asarray(estimate.t, dtype=np.float64)
    est_pose = np.asarray(estimate.pose[0], dtype=np.float64)
    navigation = navigation_series(log, est_t)
    compass = compass_series(log, estimate)
    if np.asarray(estimate.update_t).size == 0:  # no filter update: no acceptance decision
        compass["compass_accepted"] = np.full(compass["compass_t"].size, np.nan)
    keep = decimation_indices(reference.t, decimate_hz)
    alignment = scores.alignments[0] if scores.alignments else None
    pairs = scores.associations[0] if scores.associations else None
    series: dict[str, np.ndarray] = {
        "est_t": est_t.copy(),
        "est_pose": est_pose.copy(),
        **navigation,
        **compass,
        "ref_t": reference.t[keep],
        "ref_position": reference.position[keep],
        "ref_source": np.array(reference.source),
        "ref_frame": np.array(reference.frame),
        "alignment_method": np.array(scores.method),
    }
    if alignment is None or pairs is None:
        series.update(
            est_aligned_pose=np.full(est_pose.shape, np.nan),
            ref_error_t=np.zeros(0),
            ref_error_m=np.zeros(0),
            alignment_rotation_rad=np.array(np.nan),
            alignment_translation_m=np.full(2, np.nan),
        )
    else:
        moved = alignment.apply(pairs.estimate_pose)
        series.update(
            est_aligned_pose=alignment.apply(est_pose),
            ref_error_t=pairs.t.copy(),
            ref_error_m=np.linalg.norm(moved[:, :2] - pairs.reference_position, axis=1),
            alignment_rotation_rad=np.array(alignment.rotation_rad),
            alignment_translation_m=np.asarray(alignment.translation_m, dtype=np.float64),
        )
    dr = navigation["dr_pose"]
    if np.all(np.isfinite(dr)):
        series.update(_aligned_errors(log, est_t, dr, scores.method))
    else:
        series.update(
            dr_aligned_pose=np.full(dr.shape, np.nan),
            dr_error_t=np.zeros(0),
            dr_error_m=np.zeros(0),
        )
    return {
        key: np.asarray(series[key]) if key in _TEXT_KEYS else np.asarray(series[key], np.float64)
        for key in REFERENCE_SERIES_KEYS
    }
