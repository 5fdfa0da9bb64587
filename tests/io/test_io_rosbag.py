"""load_rosbag on the real Clearpath Jackal log (robot_localization test2.bag)."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from omegaconf import OmegaConf
from rosbags.highlevel import AnyReader
from scheme_support import SCHEMES, make_scheme

from fusion_arch.experiment import instantiate_dataset
from fusion_arch.io import load_rosbag
from fusion_arch.log import SensorLog

CONF = Path(__file__).resolve().parents[2] / "conf"
BAG = "jackal_test2/jackal_test2.bag"
ODOM, IMU = "/jackal_velocity_controller/odom", "/imu/data"
TRACK = 0.37559


#: What each scheme does on this log with gating=none, when it is not "returns finite poses".
#: indirect_feedback: the controller's odometry yaw rate integrates to ~7x the gyro's heading
#: change over the log, the feedback drives a scale factor to ≤ -1, and navigation rejects it
#: (a plain ValueError from fusion_arch.nav.parameters, not a SchemeError).
EXPECTED_FAILURES: dict[str, tuple[type[Exception], str]] = {}


@cache
def jackal(folder: Path, **settings: Any) -> SensorLog:
    return load_rosbag(
        folder / BAG, odometry_topic=ODOM, imu_topic=IMU, track_width_m=TRACK, **settings
    )


@pytest.fixture(scope="module")
def log(real_datasets: Path) -> SensorLog:
    return jackal(real_datasets)


def test_streams_are_finite_increasing_50_hz_over_61_s(log: SensorLog) -> None:
    assert set(log.streams) == {"encoders", "gyro", "accelerometer"}
    assert log.runs == 1
    for name, stream in log.streams.items():
        assert np.all(np.isfinite(stream.values)), name
        assert np.all(np.diff(stream.t) > 0), name
        assert stream.attrs["rate_hz"] == pytest.approx(50.0, rel=0.01), name
        assert stream.attrs["latency_s"] == 0.0 and stream.attrs["averaging"] == "instant"
        assert stream.t.size > 3000, name
    assert log.start_time == 0.0
    assert log.duration == pytest.approx(61.2, abs=0.3)
    assert log.meta["t0_s"] == pytest.approx(47.58, abs=0.01)
    assert log.meta["duplicate_stamps_dropped"] == {"odometry": 0, "imu": 0}
    assert log.nominal_track_width_m == TRACK and log.reference is None


def test_initial_heading_is_the_imu_orientation_s_first_yaw(
    log: SensorLog, real_datasets: Path
) -> None:
    """/imu/data carries an orientation: the log starts in its world frame (REP 145), as
    robot_localization's own test of this bag does (it fuses the IMU's yaw), not at heading 0."""
    with_compass = jackal(real_datasets, compass_from_imu_orientation=True)
    first_yaw = with_compass.streams["compass"].values[0, 0, 0]
    assert abs(first_yaw) > 0.3  # this bag starts 21° from its IMU's world x axis
    np.testing.assert_array_equal(log.initial_pose, [0.0, 0.0, first_yaw])
    assert "compass" not in log.streams  # only the first orientation is read
    at_zero = jackal(real_datasets, initial_heading_from_imu_orientation=False)
    np.testing.assert_array_equal(at_zero.initial_pose, np.zeros(3))


def test_encoders_reproduce_the_controller_twist(log: SensorLog, real_datasets: Path) -> None:
    with AnyReader([real_datasets / BAG]) as reader:
        connections = [c for c in reader.connections if c.topic == ODOM]
        twists = [
            reader.deserialize(raw, c.msgtype).twist.twist
            for c, _, raw in reader.messages(connections=connections)
        ]
    v = np.array([tw.linear.x for tw in twists])
    omega = np.array([tw.angular.z for tw in twists])
    left, right = log.streams["encoders"].values[0].T
    np.testing.assert_allclose((left + right) / 2, v, atol=1e-12)
    np.testing.assert_allclose((right - left) / TRACK, omega, atol=1e-12)
    assert np.ptp(omega) > 1.0  # the robot turns: the check is not trivially 0 == 0


def test_imu_mount_rotation_is_applied(log: SensorLog, real_datasets: Path) -> None:
    yawed = load_rosbag(
        real_datasets / BAG,
        odometry_topic=ODOM,
        imu_topic=IMU,
        track_width_m=TRACK,
        imu_mount_yaw_pitch_roll_deg=(90.0, 0.0, 0.0),
    )
    flipped = load_rosbag(
        real_datasets / BAG,
        odometry_topic=ODOM,
        imu_topic=IMU,
        track_width_m=TRACK,
        imu_mount_yaw_pitch_roll_deg=[0.0, 0.0, 180.0],
    )
    acc = log.streams["accelerometer"].values[0]
    yawed_acc = yawed.streams["accelerometer"].values[0]
    np.testing.assert_allclose(yawed_acc[:, 0], -acc[:, 1], atol=1e-12)
    np.testing.assert_allclose(yawed_acc[:, 1], acc[:, 0], atol=1e-12)
    gyro = log.streams["gyro"].values
    np.testing.assert_allclose(yawed.streams["gyro"].values, gyro, atol=1e-12)
    np.testing.assert_allclose(flipped.streams["gyro"].values, -gyro, atol=1e-12)
    assert np.max(np.abs(gyro)) > 0.5


def test_window_crops_without_rezeroing(real_datasets: Path) -> None:
    window = jackal(real_datasets, start_s=10.0, end_s=20.0)
    for stream in window.streams.values():
        assert stream.t[0] >= 10.0 and stream.t[-1] <= 20.0
    assert window.duration == pytest.approx(10.0, abs=0.05)


def test_saves_and_reloads_exactly(log: SensorLog, tmp_path: Path) -> None:
    again = SensorLog.load(log.save(tmp_path / "jackal.npz"))
    assert again.meta == log.meta and again.nominal_track_width_m == log.nominal_track_width_m
    np.testing.assert_array_equal(again.initial_pose, log.initial_pose)
    assert set(again.streams) == set(log.streams)
    for name, stream in log.streams.items():
        assert again.streams[name].t.tobytes() == stream.t.tobytes()
        assert again.streams[name].values.tobytes() == stream.values.tobytes()
        assert dict(again.streams[name].attrs) == dict(stream.attrs)


def test_dataset_config_instantiates_the_same_log(log: SensorLog) -> None:
    name, load = instantiate_dataset(OmegaConf.load(CONF / "dataset" / "jackal_test2.yaml"))
    assert name == "jackal_test2"
    configured = load()
    assert configured.meta == {**log.meta, "path": configured.meta["path"]}
    assert Path(configured.meta["path"]) == Path(log.meta["path"]).resolve()
    for name, stream in log.streams.items():
        np.testing.assert_array_equal(configured.streams[name].values, stream.values)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_every_scheme_on_the_jackal(log: SensorLog, scheme: str) -> None:
    rate = min(10.0, min(s.attrs["rate_hz"] for s in log.streams.values()))
    runner = make_scheme(scheme, gating="none", rate_hz=rate)
    if scheme in EXPECTED_FAILURES:
        error, message = EXPECTED_FAILURES[scheme]
        with pytest.raises(error, match=message):
            runner.run(log)
        return
    estimate = runner.run(log)
    assert estimate.pose.shape[0] == 1 and estimate.t.size > 100
    assert np.all(np.isfinite(estimate.pose))
    assert estimate.t[-1] == pytest.approx(log.end_time, abs=0.1)


def test_missing_topic_is_a_one_line_error(real_datasets: Path) -> None:
    with pytest.raises(ValueError, match=r"'/odom'.*not in the bag") as info:
        load_rosbag(real_datasets / BAG, odometry_topic="/odom", imu_topic=IMU, track_width_m=1)
    message = str(info.value)
    assert "\n" not in message and ODOM in message and IMU in message


def test_missing_file_is_a_one_line_error(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no such bag file") as info:
        load_rosbag(tmp_path / "nope.bag", odometry_topic=ODOM, imu_topic=IMU, track_width_m=1)
    assert "\n" not in str(info.value)
