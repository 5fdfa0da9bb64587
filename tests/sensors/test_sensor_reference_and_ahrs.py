"""The simulated reference sensor (a grade's ``reference``: GPS scored like a recorded log's),
the AHRS heading of the compass model, and wheel readings of a robot standing still."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from estimate_support import pose_only_estimate
from hydra.utils import instantiate
from omegaconf import OmegaConf

from fusion_arch.angles import wrap_angle
from fusion_arch.log import SensorLog
from fusion_arch.metrics.reference import score_against_reference
from fusion_arch.paths import config_dir
from fusion_arch.scenarios.magnetic import Dipole, MagneticEnvironment
from fusion_arch.sensors.base import SimulationInput
from fusion_arch.sensors.compass import ElectronicCompass
from fusion_arch.sensors.encoders import WheelEncoders
from fusion_arch.simulation import simulate
from fusion_arch.truth_sampling import pose_at

GRADE = "ugv_wheel_controller_ahrs"


def _load(group: str, name: str):
    return instantiate(OmegaConf.load(config_dir() / group / f"{name}.yaml"))


@pytest.fixture(scope="module")
def ugv_log() -> SensorLog:
    return simulate(_load("scenario", "umbmark_ccw"), _load("sensors", GRADE), runs=3, seed=5)


def test_the_reference_is_one_gps_track_per_run_that_no_stream_shares(ugv_log) -> None:
    reference = ugv_log.reference
    assert reference is not None and reference.per_run and reference.frame == "external"
    assert reference.position.shape == (3, reference.t.size, 2)
    assert "position_fix" not in ugv_log.streams  # a reference, not a sensor a scheme reads
    rate = (reference.t.size - 1) / (reference.t[-1] - reference.t[0])
    assert rate == pytest.approx(2.5, rel=1e-3)
    # K runs at once = K single runs (its own random numbers, keyed by run)
    single = simulate(_load("scenario", "umbmark_ccw"), _load("sensors", GRADE), runs=[1], seed=5)
    np.testing.assert_array_equal(single.reference.position[0], reference.position[1])
    # runs differ, and the error about the truth is metre-level (1 m white + 0.8 m bias per axis)
    assert not np.allclose(reference.position[0], reference.position[1], equal_nan=True)
    truth = pose_at(ugv_log.truth, reference.t)[:, :2]
    error = reference.position - truth[None]
    assert 0.8 < np.nanstd(error) < 2.0
    # a run's own track drops its dropouts
    track = reference.for_run(0)
    assert track.position.ndim == 2 and np.all(np.isfinite(track.position))
    assert track.t.size == int(np.all(np.isfinite(reference.position[0]), axis=1).sum())


def test_a_per_run_reference_survives_run_selection_and_the_file_format(
    ugv_log, tmp_path: Path
) -> None:
    sub = ugv_log.select_runs([2, 0])
    np.testing.assert_array_equal(sub.reference.position[0], ugv_log.reference.position[2])
    ugv_log.save(tmp_path / "ugv.npz")
    again = SensorLog.load(tmp_path / "ugv.npz")
    np.testing.assert_array_equal(again.reference.position, ugv_log.reference.position)


def test_truth_scored_against_the_simulated_gps_gives_the_gps_noise(ugv_log) -> None:
    """Scoring each run's truth against its own GPS track: the error is the GPS error alone, so
    the ATE is the noise floor any estimator meets (≈ √2 · √(1² + 0.8²) m less what the SE(2)
    alignment absorbs)."""
    t = ugv_log.truth.t[::100]
    pose = np.broadcast_to(pose_at(ugv_log.truth, t), (3, t.size, 3)).copy()
    scores = score_against_reference(ugv_log.without_truth(), pose_only_estimate(t, pose), "auto")
    assert scores.method == "se2"
    ate = scores.table["ate_rmse_m"].to_numpy()
    assert np.all((ate > 0.6) & (ate < 2.2)), ate
    assert len(set(np.round(ate, 6))) == 3  # one reference per run


def _still_beside_a_dipole(
    truth_builder, duration_s: float
) -> tuple[SimulationInput, MagneticEnvironment]:
    truth = truth_builder(duration_s, speed_m_per_s=0.0, omega_rad_per_s=0.0)
    environment = MagneticEnvironment(
        dipoles=(Dipole(position_m=(0.0, 1.2, 0.4), moment_Am2=(-200.0, 150.0, -100.0)),)
    )
    return SimulationInput(truth, environment, 0.5), environment


def test_an_ahrs_heading_starts_converged_on_a_constant_deflection(truth_builder) -> None:
    inputs, environment = _still_beside_a_dipole(truth_builder, 60.0)
    deflection = float(environment.heading_deviation(np.zeros(2)))
    assert abs(np.degrees(deflection)) > 5.0
    instant = ElectronicCompass(rate_hz=10.0)
    ahrs = ElectronicCompass(rate_hz=10.0, ahrs_time_constant_s=20.0)
    t = instant.timetable(inputs.truth, seed=0, outages=())
    raw = instant._true_quantities(inputs, t)["heading"]
    smooth = ahrs._true_quantities(inputs, t)["heading"]
    # standing still: the instantaneous compass shows the whole deflection at once
    np.testing.assert_allclose(wrap_angle(raw - inputs.truth.pose[0, 2]), deflection, atol=1e-12)
    # the AHRS starts converged (δ̄(t0) = δ) on a constant deflection and stays there
    np.testing.assert_allclose(smooth, raw, atol=1e-9)


def test_an_ahrs_heading_is_the_first_order_low_pass_of_the_deflection(truth_builder) -> None:
    """Driving past a dipole: the AHRS deflection is the exact first-order recursion of the
    instantaneous one on the truth grid (written out here as a loop), read at the instants."""
    truth = truth_builder(20.0, speed_m_per_s=0.5, omega_rad_per_s=0.05, initial_pose=(-5, 0, 0))
    environment = MagneticEnvironment(
        dipoles=(Dipole(position_m=(0.0, 1.5, 0.4), moment_Am2=(-300.0, 200.0, -100.0)),)
    )
    inputs = SimulationInput(truth, environment, 0.5)
    tau = 3.0
    ahrs = ElectronicCompass(rate_hz=10.0, ahrs_time_constant_s=tau)
    t = ahrs.timetable(truth, seed=0, outages=())
    _, instant = ahrs.measurement_windows(t)
    field = environment.field_body(truth.pose).reshape(-1, 3)
    delta = wrap_angle(environment.heading_from_body_field(field) - truth.pose[:, 2])
    low = np.empty_like(delta)
    low[0] = delta[0]
    for k in range(delta.size - 1):
        a = np.exp(-(truth.t[k + 1] - truth.t[k]) / tau)
        low[k + 1] = a * low[k] + (1 - a) * delta[k]
    expected = wrap_angle(np.interp(instant, truth.t, np.unwrap(truth.pose[:, 2]) + low))
    got = ahrs._true_quantities(inputs, t)["heading"]
    np.testing.assert_allclose(wrap_angle(got - expected), 0.0, atol=1e-9)
    assert np.max(np.abs(delta)) > np.radians(10)  # the pass deflects …
    assert np.max(np.abs(low)) < 0.8 * np.max(np.abs(delta))  # … the AHRS less, and later


def test_the_kept_ahrs_grid_serves_only_its_own_truth_environment_and_time_constant(
    truth_builder,
) -> None:
    """The AHRS heading on the truth grid is kept for the last truth (``compass._AHRS_GRID``: a
    job's one-run chunks share it); asked again it is the same array, and for another truth,
    environment or time constant it is computed afresh — equal to a computation with the cache
    emptied, unequal to the kept one."""
    from fusion_arch.sensors import compass

    def fresh(truth, environment, tau):
        compass._AHRS_GRID = compass._LastTruthGrid()
        return compass._AHRS_GRID.get(truth, environment, tau)

    truth = truth_builder(20.0, speed_m_per_s=0.5, omega_rad_per_s=0.05, initial_pose=(-5, 0, 0))
    other_truth = truth_builder(
        20.0, speed_m_per_s=0.6, omega_rad_per_s=0.05, initial_pose=(-5, 0, 0)
    )
    near = MagneticEnvironment(
        dipoles=(Dipole(position_m=(0.0, 1.5, 0.4), moment_Am2=(-300.0, 200.0, -100.0)),)
    )
    far = MagneticEnvironment(
        dipoles=(Dipole(position_m=(0.0, 3.0, 0.4), moment_Am2=(-300.0, 200.0, -100.0)),)
    )
    cases = [(truth, near, 3.0), (other_truth, near, 3.0), (truth, far, 3.0), (truth, near, 9.0)]
    expected = [fresh(*case).copy() for case in cases]
    compass._AHRS_GRID = compass._LastTruthGrid()
    kept = compass._AHRS_GRID.get(*cases[0])
    assert compass._AHRS_GRID.get(*cases[0]) is kept
    for case, value in zip(cases[1:], expected[1:], strict=True):
        got = compass._AHRS_GRID.get(*case)
        assert got is not kept
        np.testing.assert_array_equal(got, value)
        assert got.shape != expected[0].shape or not np.array_equal(got, expected[0])
    np.testing.assert_array_equal(compass._AHRS_GRID.get(*cases[0]), expected[0])


@pytest.mark.parametrize("still_reads_zero", [False, True])
def test_a_wheel_controller_reports_zero_while_the_wheels_stand_still(
    truth_builder, still_reads_zero: bool
) -> None:
    truth = truth_builder(10.0, speed_m_per_s=lambda t: np.where((t > 3.0) & (t < 7.0), 0.5, 0.0))
    encoders = WheelEncoders(
        rate_hz=10.0, speed_noise_std_m_per_s=0.01, still_reads_zero=still_reads_zero
    )
    out = encoders.simulate(truth, None, 0.5, seed=3, run_indices=[0, 1])
    values = out.stream.values
    t = out.stream.t
    still = (t < 2.9) | (t > 7.2)
    moving = (t > 3.3) & (t < 6.9)
    assert np.all(values[:, moving] != 0.0)
    assert np.all(values[:, still] == 0.0) == still_reads_zero
