"""compute_metrics: columns, parameter errors, divergence rule, a real scheme run."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from metrics_support import estimate_of, log_with, scheme_run, straight_truth

from fusion_arch.metrics import METRIC_COLUMNS, compute_metrics
from fusion_arch.nav.parameters import PARAMETER_NAMES
from fusion_arch.truth_sampling import pose_at


def _corridor(runs: int = 3):
    truth = straight_truth()  # 7 m
    t = np.linspace(0.0, truth.t[-1], 101)
    pose = np.repeat(pose_at(truth, t)[None], runs, axis=0)
    return log_with(truth, runs=runs), t, pose


def test_columns_are_the_results_format_metrics():
    expected = (
        ["final_err_m", "final_err_along_m", "final_err_cross_m", "ate_rmse_m"]
        + ["heading_rmse_deg", "final_heading_err_deg", "drift_pct", "rpe_trans_m_per_m"]
        + ["nees_pose_mean", "nis_mean"]
        + [f"param_err_{n}" for n in PARAMETER_NAMES]
        + ["compass_accept_rate", "compass_precision", "compass_recall"]
        + ["final_err_exceeds_limit", "diverged", "diverged_reason"]
    )
    assert list(METRIC_COLUMNS) == expected
    log, t, pose = _corridor()
    frame = compute_metrics(log, estimate_of(t, pose))
    assert list(frame.columns) == expected
    assert len(frame) == 3 and list(frame.index) == [0, 1, 2]
    assert frame.diverged.dtype == bool and frame.final_err_exceeds_limit.dtype == bool
    numeric = frame.drop(columns=["final_err_exceeds_limit", "diverged", "diverged_reason"])
    assert numeric.dtypes.eq(np.float64).all()


def test_parameter_error_uses_the_last_update_and_the_track_end():
    log, t, pose = _corridor(runs=2)
    n_enc = log.streams["encoders"].t.size
    track = np.linspace(0.0, 0.005, n_enc)[None].repeat(2, axis=0)
    constants = {n: np.zeros(2) for n in PARAMETER_NAMES} | {"s_right": np.array([0.002, -0.001])}
    log = replace(log, truth=log.truth.with_parameters(constants, {"s_left": track}))
    params = np.zeros((2, 3, 10))
    params[:, -1, 0] = 0.01  # s_left estimate at the last update
    params[:, 0, 1] = 0.5  # an early s_right estimate must not matter
    frame = compute_metrics(log, estimate_of(t, pose, update_t=t[[10, 50, 100]], parameters=params))
    np.testing.assert_allclose(frame.param_err_s_left, [0.005, 0.005], atol=1e-15)
    np.testing.assert_allclose(frame.param_err_s_right, [-0.002, 0.001], atol=1e-15)
    assert frame.param_err_b_compass.eq(0.0).all()
    baseline = compute_metrics(log, estimate_of(t, pose))
    assert baseline.filter(like="param_err_").isna().all().all()
    assert baseline.nees_pose_mean.isna().all() and baseline.nis_mean.isna().all()


def test_divergence_flags_and_reasons():
    log, t, pose = _corridor(runs=5)
    pose = pose.copy()
    pose[1, 40, 0] = np.nan  # non-finite pose
    pose[1, 100, 2] = np.inf
    pose[2, -1, 1] += 1.75  # limit is 10 % of 7 m + 1 m = 1.7 m
    pose[3, -1, 1] += 1.65  # below the limit
    cov = np.broadcast_to(np.eye(3) * 1e-2, (5, 2, 3, 3)).copy()
    cov[[2, 3]] = np.eye(3) * 4.0  # large final errors the covariance (2 m) accounts for
    cov[4] = np.eye(3) * 1e-8  # 1 cm error against a 0.1 mm standard deviation
    pose[4, [50, 100], 0] += 0.01
    frame = compute_metrics(log, estimate_of(t, pose, update_t=t[[50, 100]], pose_covariance=cov))
    # a large final error is not divergence; it has its own column
    assert frame.final_err_exceeds_limit.tolist() == [False, False, True, False, False]
    assert frame.diverged.tolist() == [False, True, False, False, True]
    assert frame.diverged_reason.tolist() == [
        "",
        "non-finite pose",
        "",
        "",
        "NEES > 75 over 10 s",
    ]
    assert frame.loc[1, ["final_err_m", "ate_rmse_m", "rpe_trans_m_per_m"]].isna().all()
    assert frame.final_err_m[2] == pytest.approx(1.75)
    assert frame.nees_pose_mean[4] == pytest.approx(0.01**2 / 1e-8, rel=1e-9)


def test_reasons_are_joined_when_several_hold():
    log, t, pose = _corridor(runs=1)
    pose = pose.copy()
    pose[0, 50:, 1] += 2.0
    cov = np.broadcast_to(np.eye(3) * 1e-6, (1, 1, 3, 3)).copy()
    estimate = estimate_of(t, pose, update_t=t[[100]], pose_covariance=cov)
    flags = {"covariance not finite": np.array([True])}
    frame = compute_metrics(log, replace(estimate, flags=flags))
    assert frame.diverged_reason[0] == "covariance not finite; NEES > 75 over 10 s"
    assert bool(frame.final_err_exceeds_limit[0])


def test_nis_far_outside_its_band_for_a_window_is_divergence():
    log, t, pose = _corridor(runs=2)
    update_t = t  # updates every 0.25 s
    nis = np.ones((2, update_t.size))
    nis[1, 40:60] = 400.0  # 5 s of NIS/dof = 100 in run 1 ...
    estimate = replace(
        estimate_of(t, pose, update_t=update_t),
        nis=nis,
        nis_dof=np.full((2, update_t.size), 4.0),
    )
    frame = compute_metrics(log, estimate)
    assert frame.diverged.tolist() == [False, True]  # ... a 10 s window averages ≈ 50 > 25
    assert frame.diverged_reason[1] == "NIS > 25 per dof over 10 s"


def test_bad_input_is_refused():
    log, t, pose = _corridor(runs=2)
    with pytest.raises(ValueError, match="truth"):
        compute_metrics(log.without_truth(), estimate_of(t, pose))
    with pytest.raises(ValueError, match="runs"):
        compute_metrics(log, estimate_of(t, pose[:1]))


def test_real_indirect_feedback_run_has_finite_metrics():
    log, est = scheme_run("indirect_feedback")
    frame = compute_metrics(log, est)
    assert list(frame.columns) == list(METRIC_COLUMNS) and len(frame) == 3
    numeric = frame.drop(columns=["final_err_exceeds_limit", "diverged", "diverged_reason"])
    assert np.isfinite(numeric.to_numpy()).all()
    assert not frame.diverged.any() and frame.diverged_reason.eq("").all()
    np.testing.assert_allclose(
        frame.final_err_m, np.hypot(frame.final_err_along_m, frame.final_err_cross_m), rtol=1e-12
    )
    distance = log.truth.distance_travelled()
    assert distance == pytest.approx(7.0, abs=0.01)
    np.testing.assert_allclose(frame.drift_pct, 100 * frame.final_err_m / distance, rtol=1e-3)
    assert frame.compass_accept_rate.between(0, 1).all()
    assert frame.compass_precision.between(0, 1).all() and frame.compass_recall.between(0, 1).all()
    assert (frame.nees_pose_mean > 0).all() and (frame.nis_mean > 0).all()
