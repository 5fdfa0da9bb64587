"""Metrics of a recorded log against its reference track (no truth)."""

from __future__ import annotations

import numpy as np
import pytest
from estimate_support import pose_only_estimate

from fusion_arch.log import Reference, SensorLog, Stream
from fusion_arch.metrics.alignment import Alignment, AlignmentError, resolve_align_method
from fusion_arch.metrics.reference import reference_metrics, score_against_reference
from fusion_arch.metrics.table import METRIC_COLUMNS


def _log(reference: Reference | None) -> SensorLog:
    t = np.linspace(0.0, 10.0, 101)
    stream = Stream(t=t, values=np.zeros((2, t.size, 2)), attrs={"rate_hz": 10.0})
    return SensorLog(
        streams={"encoders": stream},
        initial_pose=np.zeros(3),
        nominal_track_width_m=0.4,
        reference=reference,
    )


def test_final_error_split_along_and_across_the_reference_path() -> None:
    t = np.linspace(0.0, 10.0, 101)
    reference = Reference(
        t=t, position=np.stack([0.7 * t, np.zeros_like(t)], axis=1), source="test", frame="odometry"
    )
    truth_like = np.stack([0.7 * t, np.zeros_like(t), np.zeros_like(t)], axis=1)
    offset = np.array([0.15, 0.04, 0.0])
    poses = np.stack([truth_like, truth_like + offset * (t[:, None] / 10.0)])
    table = reference_metrics(_log(reference), pose_only_estimate(t, poses))
    assert list(table.columns) == list(METRIC_COLUMNS)
    np.testing.assert_allclose(table["final_err_m"], [0.0, np.hypot(0.15, 0.04)], atol=1e-12)
    np.testing.assert_allclose(table["final_err_along_m"], [0.0, 0.15], atol=1e-12)
    np.testing.assert_allclose(table["final_err_cross_m"], [0.0, 0.04], atol=1e-12)
    ramp = np.hypot(0.15, 0.04) * t / 10.0
    np.testing.assert_allclose(table["ate_rmse_m"][1], np.sqrt(np.mean(ramp**2)), rtol=1e-12)
    np.testing.assert_allclose(table["drift_pct"][1], 100 * np.hypot(0.15, 0.04) / 7.0, rtol=1e-12)
    assert table["nees_pose_mean"].isna().all() and not table["diverged"].any()


def test_without_reference_only_divergence_is_scored() -> None:
    t = np.linspace(0.0, 10.0, 101)
    poses = np.zeros((2, t.size, 3))
    poses[1, 50, 0] = np.nan
    table = reference_metrics(_log(None), pose_only_estimate(t, poses))
    assert table["final_err_m"].isna().all()
    assert table["diverged"].tolist() == [False, True]
    assert table["diverged_reason"].tolist() == ["", "non-finite pose"]


# ---------------------------------------------------------------- alignment and association
def _curve(t: np.ndarray) -> np.ndarray:
    return np.stack([0.5 * t, 2.0 * np.sin(0.3 * t), np.arctan2(0.6 * np.cos(0.3 * t), 0.5)], 1)


def test_auto_aligns_an_external_reference_and_recovers_the_frame_exactly() -> None:
    t = np.linspace(0.0, 10.0, 101)
    odometry = _curve(t)
    frame = Alignment("se2", 1.1, (5.0, -3.0))
    reference = Reference(t=t[::5], position=frame.apply(odometry)[::5, :2], frame="external")
    scores = score_against_reference(_log(reference), pose_only_estimate(t, odometry[None]))
    assert scores.method == "se2" and scores.requested == "auto"
    found = scores.alignments[0]
    np.testing.assert_allclose(found.rotation_rad, 1.1, atol=1e-12)
    np.testing.assert_allclose(found.translation_m, (5.0, -3.0), atol=1e-12)
    assert scores.table["ate_rmse_m"].iloc[0] < 1e-12
    unaligned = reference_metrics(
        _log(reference), pose_only_estimate(t, odometry[None]), align="none"
    )
    assert unaligned["ate_rmse_m"].iloc[0] > 3.0  # the frames differ by metres
    meta = scores.meta()
    assert meta["runs"][0]["rotation_deg"] == pytest.approx(np.degrees(1.1))
    assert meta["reference_frame"] == "external" and meta["method"] == "se2"


def test_odometry_frame_reference_is_not_aligned_by_auto() -> None:
    t = np.linspace(0.0, 10.0, 101)
    odometry = _curve(t)
    shifted = odometry[:, :2] + [0.3, 0.0]  # a real start error the alignment must not hide
    reference = Reference(t=t, position=shifted, frame="odometry")
    scores = score_against_reference(_log(reference), pose_only_estimate(t, odometry[None]))
    assert scores.method == "none"
    np.testing.assert_allclose(scores.table["ate_rmse_m"], [0.3], atol=1e-12)
    se2 = reference_metrics(_log(reference), pose_only_estimate(t, odometry[None]), align="se2")
    assert se2["ate_rmse_m"].iloc[0] < 1e-12


def test_first_pose_uses_the_reference_heading_or_only_translates() -> None:
    t = np.linspace(0.0, 10.0, 101)
    odometry = _curve(t)
    frame = Alignment("se2", -0.5, (1.0, 2.0))
    moved = frame.apply(odometry)
    with_heading = Reference(t=t, position=moved[:, :2], heading=moved[:, 2])
    found = score_against_reference(
        _log(with_heading), pose_only_estimate(t, odometry[None]), "first_pose"
    ).alignments[0]
    np.testing.assert_allclose(
        [found.rotation_rad, *found.translation_m], [-0.5, 1.0, 2.0], atol=1e-12
    )
    gps_like = Reference(t=t, position=moved[:, :2])
    found = score_against_reference(
        _log(gps_like), pose_only_estimate(t, odometry[None]), "first_pose"
    )
    assert found.alignments[0].rotation_rad == 0.0
    np.testing.assert_allclose(found.alignments[0].translation_m, moved[0, :2] - odometry[0, :2])


def test_reference_stamps_outside_the_estimate_are_dropped_and_inside_interpolated() -> None:
    t = np.linspace(0.0, 10.0, 101)
    odometry = _curve(t)
    ref_t = np.arange(-2.0, 12.0, 0.37)
    exact = _curve(ref_t)  # the curve itself at the reference stamps
    reference = Reference(t=ref_t, position=exact[:, :2], frame="odometry")
    scores = score_against_reference(_log(reference), pose_only_estimate(t, odometry[None]))
    pairs = scores.associations[0]
    inside = (ref_t >= 0.0) & (ref_t <= 10.0)
    np.testing.assert_array_equal(pairs.t, ref_t[inside])
    # linear interpolation of a 10 Hz sampling of a smooth curve: millimetres, not zero
    assert 0 < scores.table["ate_rmse_m"].iloc[0] < 5e-3


def test_along_cross_need_a_reference_direction_longer_than_its_noise() -> None:
    t = np.linspace(0.0, 10.0, 101)
    straight = np.stack([0.1 * t, np.zeros_like(t), np.zeros_like(t)], 1)  # 1 m in total
    covariance = np.tile(np.diag([0.25, 0.25]), (t.size, 1, 1))  # σ = 0.5 m: chord ≥ 2.5 m
    noisy = Reference(
        t=t, position=straight[:, :2], position_covariance=covariance, frame="odometry"
    )
    table = reference_metrics(
        _log(noisy), pose_only_estimate(t, (straight + np.array([0.0, 0.1, 0.0]))[None])
    )
    assert np.isnan(table["final_err_along_m"].iloc[0]) and np.isnan(
        table["final_err_cross_m"].iloc[0]
    )
    np.testing.assert_allclose(table["final_err_m"], [0.1], atol=1e-12)
    # drift per path: GPS-like noise steps below 3 σ are merged, the path counts 0 m → NaN
    assert np.isnan(table["drift_pct"].iloc[0])
    clean = Reference(t=t, position=straight[:, :2], frame="odometry")
    table = reference_metrics(
        _log(clean), pose_only_estimate(t, (straight + np.array([0.0, 0.1, 0.0]))[None])
    )
    np.testing.assert_allclose(
        table[["final_err_along_m", "final_err_cross_m"]], [[0.0, 0.1]], atol=1e-12
    )
    np.testing.assert_allclose(table["drift_pct"], [10.0], rtol=1e-12)


def test_heading_metrics_with_a_reference_heading() -> None:
    t = np.linspace(0.0, 10.0, 101)
    odometry = _curve(t)
    reference = Reference(
        t=t, position=odometry[:, :2], heading=odometry[:, 2] - 0.02, frame="odometry"
    )
    table = reference_metrics(_log(reference), pose_only_estimate(t, odometry[None]))
    np.testing.assert_allclose(table["heading_rmse_deg"], [np.degrees(0.02)], rtol=1e-9)
    np.testing.assert_allclose(table["final_heading_err_deg"], [np.degrees(0.02)], rtol=1e-9)
    assert np.isfinite(table["rpe_trans_m_per_m"].iloc[0])


def test_unknown_align_is_a_one_line_error() -> None:
    t = np.linspace(0.0, 10.0, 101)
    reference = Reference(t=t, position=_curve(t)[:, :2])
    with pytest.raises(
        AlignmentError, match=r"metrics.align must be one of none, first_pose, se2, auto"
    ):
        score_against_reference(_log(reference), pose_only_estimate(t, _curve(t)[None]), "sim3")
    assert resolve_align_method("auto", "external") == "se2"
    assert resolve_align_method("auto", "odometry") == "none"
    assert resolve_align_method(None, "odometry") == "none"
