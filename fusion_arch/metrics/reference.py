"""Metrics of a recorded log against its reference track (no simulated truth), scored like evo.

A recorded log has no truth; many carry a reference (:class:`fusion_arch.log.Reference`: ground
truth, GPS, motion capture, another estimator) in the log's odometry frame or in an external one.
Per run:

1. **Association** (:mod:`.association`): every reference stamp inside the estimate's time span
   pairs with the estimate interpolated there; stamps outside the span are dropped.
2. **Alignment** (:mod:`.alignment`, ``metrics.align``): ``none``, ``first_pose`` (evo
   ``--align_origin``), ``se2`` (Umeyama without scale, evo ``--align``) or ``auto`` (``se2``
   for an external reference, ``none`` for one in the odometry frame), estimated on the pairs.
3. **Scores** on the aligned pairs, in the columns of :data:`~fusion_arch.metrics.table.METRIC_COLUMNS`:

   * ``ate_rmse_m``: APE translation RMSE (evo ``APE(PoseRelation.translation_part)``,
     statistic ``rmse``) over the pairs;
   * ``final_err_m``: the APE translation error of the last pair (the last reference stamp at
     or before the estimate's end); ``final_err_along_m`` / ``final_err_cross_m`` split it along
     the reference's direction of travel at its end and the left normal — the chord from the
     last paired reference sample back to the latest earlier one at least
     :func:`end_direction_distance_m` away. Where the reference never gets that far from its end
     point (the robot did not move), there is no direction: NaN;
   * ``drift_pct``: ``final_err_m`` per reference path length over the pairs, the path summed
     over steps of at least 3 σ (σ: the reference's typical position standard deviation, 0 when
     it gives no covariance), so GPS noise does not lengthen the path;
   * with a reference heading (pose topics, TUM files): ``heading_rmse_deg`` and
     ``final_heading_err_deg`` (θ̂ + φ − θ_ref, wrapped) and ``rpe_trans_m_per_m`` (evo RPE
     translation over 1 m segments of the estimate's path, divided by 1 m; alignment-free).

Metrics that need truth (NEES, parameter errors, compass precision/recall) are NaN. A run whose
pose is not finite is flagged ``diverged`` ("non-finite pose") and not scored; the other
divergence reasons that need no truth (the scheme's flags, NIS far outside its band) apply too
(:mod:`fusion_arch.metrics.divergence`). A log with neither
truth nor reference yields NaN everywhere but ``diverged``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from fusion_arch.angles import wrap_angle
from fusion_arch.estimate import Estimate
from fusion_arch.log import Reference, SensorLog
from fusion_arch.metrics.alignment import (
    Alignment,
    AlignmentError,
    align_to_reference,
    resolve_align_method,
)
from fusion_arch.metrics.association import Association, associate
from fusion_arch.metrics.divergence import divergence
from fusion_arch.metrics.table import METRIC_COLUMNS, RPE_DELTA_M
from fusion_arch.metrics.trajectory import rpe_translation_rmse

__all__ = [
    "END_DIRECTION_DISTANCE_M",
    "ReferenceScores",
    "end_direction_distance_m",
    "reference_metrics",
    "score_against_reference",
]

#: [m] least distance back from the end over which the reference's end direction is taken.
END_DIRECTION_DISTANCE_M = 0.5
#: the end-direction chord is at least this many reference standard deviations long
END_DIRECTION_SIGMAS = 5.0
#: path steps shorter than this many reference standard deviations are merged (drift_pct)
PATH_STEP_SIGMAS = 3.0


@dataclass(frozen=True)
class ReferenceScores:
    """The metric table and, per run, the association and alignment behind it."""

    table: pd.DataFrame
    requested: str
    method: str
    reference_frame: str | None
    reference_source: str
    alignments: list[Alignment | None] = field(default_factory=list)
    associations: list[Association | None] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    def meta(self) -> dict[str, Any]:
        """The record of ``meta.json['alignment']``."""
        return {
            "requested": self.requested,
            "method": self.method,
            "reference_frame": self.reference_frame,
            "reference_source": self.reference_source,
            "association": "estimate interpolated at the reference stamps inside its span",
            "runs": [None if a is None else a.as_dict() for a in self.alignments],
            "problems": sorted(set(self.problems)),
        }


def reference_noise_m(reference: Reference) -> float:
    """[m] the reference's typical position standard deviation: the median over samples of
    √(largest eigenvalue of the covariance); 0 without covariance."""
    cov = reference.position_covariance
    if cov is None:
        return 0.0
    finite = np.all(np.isfinite(cov), axis=(1, 2))
    if not np.any(finite):
        return 0.0
    largest = np.linalg.eigvalsh(0.5 * (cov[finite] + np.swapaxes(cov[finite], 1, 2)))[:, -1]
    return float(np.sqrt(max(float(np.median(largest)), 0.0)))


def end_direction_distance_m(reference: Reference) -> float:
    """[m] chord length of the end direction: max(0.5 m, 5 σ)."""
    return max(END_DIRECTION_DISTANCE_M, END_DIRECTION_SIGMAS * reference_noise_m(reference))


def _end_direction(position: np.ndarray, distance_m: float) -> np.ndarray | None:
    """Unit vector from the latest sample ≥ ``distance_m`` from the end point to the end point."""
    gap = np.linalg.norm(position - position[-1], axis=1)
    far = np.flatnonzero(gap >= distance_m)
    if far.size == 0:
        return None
    direction = position[-1] - position[int(far[-1])]
    return direction / np.linalg.norm(direction)


def path_length_m(position: np.ndarray, min_step_m: float) -> float:
    """[m] path length of (N, 2) positions over steps of at least ``min_step_m`` (greedy: a
    sample counts once it is that far from the last counted one; 0 gives the plain sum)."""
    if min_step_m <= 0:
        return float(np.sum(np.linalg.norm(np.diff(position, axis=0), axis=1)))
    total, last = 0.0, position[0]
    for point in position[1:]:
        step = float(np.linalg.norm(point - last))
        if step >= min_step_m:
            total += step
            last = point
    return total


def _empty_table(estimate: Estimate) -> tuple[pd.DataFrame, np.ndarray]:
    k = estimate.runs
    table = pd.DataFrame({name: np.full(k, np.nan) for name in METRIC_COLUMNS})
    finite = np.all(np.isfinite(estimate.pose), axis=(1, 2))
    diverged, reasons = divergence(estimate)
    table["diverged"] = diverged
    table["diverged_reason"] = np.array(reasons, dtype=object)
    table["final_err_exceeds_limit"] = False
    return table, finite


def _score_run(
    pairs: Association, alignment: Alignment, reference: Reference, end_distance: float
) -> dict[str, float]:
    aligned = alignment.apply(pairs.estimate_pose)
    error = aligned[:, :2] - pairs.reference_position
    scores = {
        "ate_rmse_m": float(np.sqrt(np.mean(np.sum(error * error, axis=1)))),
        "final_err_m": float(np.linalg.norm(error[-1])),
    }
    direction = _end_direction(pairs.reference_position, end_distance)
    if direction is not None:
        scores["final_err_along_m"] = float(error[-1] @ direction)
        scores["final_err_cross_m"] = float(error[-1] @ np.array([-direction[1], direction[0]]))
    path = path_length_m(pairs.reference_position, PATH_STEP_SIGMAS * reference_noise_m(reference))
    if path > 0:
        scores["drift_pct"] = 100.0 * scores["final_err_m"] / path
    if pairs.reference_heading is not None:
        heading_error = wrap_angle(aligned[:, 2] - pairs.reference_heading)
        scores["heading_rmse_deg"] = float(np.degrees(np.sqrt(np.mean(heading_error**2))))
        scores["final_heading_err_deg"] = float(np.degrees(heading_error[-1]))
        reference_pose = np.column_stack([pairs.reference_position, pairs.reference_heading])
        scores["rpe_trans_m_per_m"] = (
            rpe_translation_rmse(pairs.estimate_pose, reference_pose, RPE_DELTA_M) / RPE_DELTA_M
        )
    return scores


def score_against_reference(
    log: SensorLog, estimate: Estimate, align: str | None = "auto"
) -> ReferenceScores:
    """Per-run metrics against ``log.reference`` with the alignment ``align`` (module doc).

    Raises :class:`~fusion_arch.metrics.alignment.AlignmentError` for an unknown ``align``.
    """
    requested = "auto" if align is None else str(align)
    reference = log.reference
    frame = None if reference is None else reference.frame
    method = resolve_align_method(requested, frame or "external")
    table, finite = _empty_table(estimate)
    scores = ReferenceScores(
        table=table,
        requested=requested,
        method=method,
        reference_frame=frame,
        reference_source="" if reference is None else reference.source,
        alignments=[None] * estimate.runs,
        associations=[None] * estimate.runs,
    )
    if reference is None:
        return scores
    for r in range(estimate.runs):
        if not finite[r]:
            continue
        track = reference.for_run(r)
        pairs = associate(track, estimate.t, estimate.pose[r])
        try:
            alignment = align_to_reference(
                method, pairs.estimate_pose, pairs.reference_position, pairs.reference_heading
            )
        except AlignmentError as exc:
            scores.problems.append(str(exc))
            continue
        scores.alignments[r] = alignment
        scores.associations[r] = pairs
        end_distance = end_direction_distance_m(track)
        for name, value in _score_run(pairs, alignment, track, end_distance).items():
            table.loc[r, name] = value
    return scores


def reference_metrics(
    log: SensorLog, estimate: Estimate, align: str | None = "auto"
) -> pd.DataFrame:
    """One row per run with :data:`METRIC_COLUMNS`, scored against ``log.reference``."""
    return score_against_reference(log, estimate, align).table
