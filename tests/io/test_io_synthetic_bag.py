"""load_rosbag on synthetic ROS 1 and ROS 2 bags written with rosbags from a known trajectory.

The IMU is mounted upside down and turned (yaw 90°, roll 180°), the reference is a NavSatFix
track, there is no magnetometer (bag_support.py describes the bag). The loader must give back
the base-frame gyro, accelerometer and compass heading and the east/north track.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from bag_support import (
    CHATTER,
    DURATION_S,
    FIX,
    HEADING0,
    IMU,
    MAG,
    MOCAP,
    MOCAP_ROTATION_RAD,
    MOCAP_TRANSLATION_M,
    ODOM,
    STAMP0_NS,
    SyntheticBag,
    acceleration,
    field_in_base,
    heading,
    position,
    speed,
    write_synthetic_bag,
    yaw_rate,
)
from hydra import compose, initialize_config_module

from fusion_arch.angles import wrap_angle
from fusion_arch.experiment import instantiate_dataset
from fusion_arch.io import load_rosbag
from fusion_arch.log import SensorLog
from fusion_arch.paths import CONFIG_MODULE

TRACK = 0.5
#: [m] the east/north of the loader (tangent plane at the first valid fix) and the generator's
#: (tangent plane at the datum, 0.25 m away) differ by the tilt between the two planes, ~1e-7 m
ENU_TOLERANCE_M = 1e-6


@pytest.fixture(scope="module", params=["ros1", "ros2"])
def bag(request, tmp_path_factory) -> SyntheticBag:
    folder = tmp_path_factory.mktemp(request.param)
    return write_synthetic_bag(folder, ros2=request.param == "ros2")


def load(bag: SyntheticBag, **settings) -> SensorLog:
    options = {
        "odometry_topic": ODOM,
        "imu_topic": IMU,
        "track_width_m": TRACK,
        "imu_mount_yaw_pitch_roll_deg": list(bag.mount_yaw_pitch_roll_deg),
        **settings,
    }
    return load_rosbag(bag.path, **options)


def test_round_trip_recovers_base_frame_imu_compass_and_gps_track(bag: SyntheticBag) -> None:
    log = load(bag, navsat_topic=FIX, compass_from_imu_orientation=True)
    assert set(log.streams) == {"encoders", "gyro", "accelerometer", "compass"}
    assert log.meta["t0_ns"] == STAMP0_NS  # header stamps, not the 5 ms later record times
    np.testing.assert_allclose(log.streams["encoders"].t, bag.odom_t, atol=1e-9)
    for name in ("gyro", "accelerometer", "compass"):
        np.testing.assert_allclose(log.streams[name].t, bag.imu_t, atol=1e-9)
    left, right = log.streams["encoders"].values[0].T
    np.testing.assert_allclose((left + right) / 2, speed(bag.odom_t), atol=1e-12)
    np.testing.assert_allclose((right - left) / TRACK, yaw_rate(bag.odom_t), atol=1e-12)
    np.testing.assert_allclose(log.streams["gyro"].values[0, :, 0], yaw_rate(bag.imu_t), atol=1e-12)
    accel = log.streams["accelerometer"].values[0]
    np.testing.assert_allclose(accel[:, 0], acceleration(bag.imu_t), atol=1e-12)
    np.testing.assert_allclose(accel[:, 1], speed(bag.imu_t) * yaw_rate(bag.imu_t), atol=1e-12)
    compass = log.streams["compass"].values[0, :, 0]
    assert np.all(np.abs(compass) <= np.pi)  # wrapped
    np.testing.assert_allclose(wrap_angle(compass - heading(bag.imu_t)), 0.0, atol=1e-9)
    assert np.ptp(np.unwrap(compass)) > 2.0  # the robot turns: not a trivially constant check
    reference = log.reference
    assert reference.frame == "external" and reference.heading is None
    np.testing.assert_allclose(reference.t, bag.fix_t, atol=1e-9)  # the two bad fixes skipped
    np.testing.assert_allclose(reference.position, bag.fix_enu, atol=ENU_TOLERANCE_M)
    assert np.ptp(reference.position[:, 0]) > 3.0 and np.ptp(reference.position[:, 1]) > 3.0
    np.testing.assert_array_equal(reference.position_covariance, bag.fix_covariance)
    assert log.meta["navsat_fixes_skipped"] == 2


def test_initial_pose_takes_the_first_compass_heading(bag: SyntheticBag) -> None:
    log = load(bag, navsat_topic=FIX, compass_from_imu_orientation=True)
    expected = heading(bag.imu_t[:1])[0]
    np.testing.assert_allclose(log.initial_pose, [0.0, 0.0, expected], atol=1e-12)
    without = load(bag, navsat_topic=FIX)
    assert "compass" not in without.streams  # the first orientation sets the frame, no more
    np.testing.assert_allclose(without.initial_pose, [0.0, 0.0, expected], atol=1e-12)
    assert "IMU's first orientation" in without.meta["initial_pose_origin"]
    at_zero = load(bag, navsat_topic=FIX, initial_heading_from_imu_orientation=False)
    np.testing.assert_array_equal(at_zero.initial_pose, np.zeros(3))
    assert at_zero.meta["initial_heading_from_imu_orientation"] is False


def test_initial_heading_skips_imu_messages_without_orientation(tmp_path: Path) -> None:
    (tmp_path / "some").mkdir()
    (tmp_path / "none").mkdir()
    flagged = write_synthetic_bag(tmp_path / "some", orientationless=5)
    log = load(flagged, navsat_topic=FIX)
    np.testing.assert_allclose(log.initial_pose[2], heading(flagged.imu_t[5:6])[0], atol=1e-12)
    assert abs(heading(flagged.imu_t[5:6])[0] - heading(flagged.imu_t[:1])[0]) > 1e-6
    assert log.meta["initial_heading_time_s"] == pytest.approx(flagged.imu_t[5], abs=1e-9)
    none = write_synthetic_bag(tmp_path / "none", orientationless=10**6)
    np.testing.assert_array_equal(load(none, navsat_topic=FIX).initial_pose, np.zeros(3))


def test_ignoring_the_mount_gives_the_imu_frame_not_the_base_frame(bag: SyntheticBag) -> None:
    wrong = load(
        bag, imu_mount_yaw_pitch_roll_deg=[0.0, 0.0, 0.0], compass_from_imu_orientation=True
    )
    np.testing.assert_allclose(
        wrong.streams["gyro"].values[0, :, 0], -yaw_rate(bag.imu_t), atol=1e-12
    )  # upside down: z flips
    compass = wrong.streams["compass"].values[0, :, 0]
    np.testing.assert_allclose(
        wrap_angle(compass - heading(bag.imu_t) - np.pi / 2), 0.0, atol=1e-9
    )  # the IMU's x axis points 90° left of the base's


def test_pose_topic_reference_keeps_its_frame_and_heading(bag: SyntheticBag) -> None:
    log = load(bag, reference_topic=MOCAP)
    reference = log.reference
    assert reference.frame == "external" and reference.position_covariance is None
    c, s = np.cos(MOCAP_ROTATION_RAD), np.sin(MOCAP_ROTATION_RAD)
    expected = position(bag.mocap_t) @ np.array([[c, -s], [s, c]]).T + MOCAP_TRANSLATION_M
    np.testing.assert_allclose(reference.t, bag.mocap_t, atol=1e-9)
    np.testing.assert_allclose(reference.position, expected, atol=1e-12)
    np.testing.assert_allclose(
        wrap_angle(reference.heading - heading(bag.mocap_t) - MOCAP_ROTATION_RAD), 0, atol=1e-9
    )
    assert "geometry_msgs/msg/PoseStamped" in reference.source


def test_odometry_frame_reference_sets_the_initial_pose(bag: SyntheticBag) -> None:
    log = load(bag, reference_topic=ODOM, reference_frame="odometry")
    reference = log.reference
    assert reference.frame == "odometry"
    np.testing.assert_allclose(log.initial_pose, [0.0, 0.0, HEADING0], atol=1e-12)
    np.testing.assert_allclose(reference.position, position(bag.odom_t), atol=1e-12)
    np.testing.assert_allclose(
        reference.position_covariance, np.tile(np.diag([0.01, 0.02]), (bag.odom_t.size, 1, 1))
    )


def test_magnetometer_is_rotated_into_the_base_frame(tmp_path: Path) -> None:
    bag = write_synthetic_bag(tmp_path, magnetometer=True)
    log = load(bag, magnetometer_topic=MAG)
    magnetometer = log.streams["magnetometer"]
    np.testing.assert_allclose(magnetometer.t, bag.mag_t, atol=1e-9)
    np.testing.assert_allclose(magnetometer.values[0], field_in_base(bag.mag_t), atol=1e-18)
    own_mount = load(
        bag, magnetometer_topic=MAG, magnetometer_mount_yaw_pitch_roll_deg=[0.0, 0.0, 0.0]
    )
    np.testing.assert_allclose(  # the IMU frame instead: z flipped by the 180° roll
        own_mount.streams["magnetometer"].values[0, :, 2], -field_in_base(bag.mag_t)[:, 2]
    )


def _tum_and_csv(folder: Path, bag: SyntheticBag) -> tuple[Path, Path]:
    t = bag.mocap_t
    xy = position(t)
    theta = heading(t)
    stamps = STAMP0_NS * 1e-9 + t  # the bag's header clock
    tum = folder / "reference.tum"
    tum.write_text(
        "# t x y z qx qy qz qw\n"
        + "".join(
            f"{s:.9f} {x:.12f} {y:.12f} 0 0 0 {np.sin(h / 2):.15f} {np.cos(h / 2):.15f}\n"
            for s, (x, y), h in zip(stamps, xy, theta, strict=True)
        )
    )
    csv = folder / "reference.csv"
    csv.write_text(
        "t,x,y,yaw,cov_xx,cov_xy,cov_yy,quality\n"
        + "".join(
            f"{s:.9f},{x:.12f},{y:.12f},{h:.15f},0.04,0.01,0.09,good\n"
            for s, (x, y), h in zip(stamps, xy, theta, strict=True)
        )
    )
    return tum, csv


def test_tum_and_csv_reference_files(bag: SyntheticBag, tmp_path: Path) -> None:
    tum, csv = _tum_and_csv(tmp_path, bag)
    for path in (tum, csv):
        log = load(bag, reference_file=str(path), reference_frame="odometry")
        reference = log.reference
        assert reference.frame == "odometry"
        np.testing.assert_allclose(reference.t, bag.mocap_t, atol=2e-6)  # float64 at 1.7e9 s
        np.testing.assert_allclose(reference.position, position(bag.mocap_t), atol=1e-11)
        np.testing.assert_allclose(
            wrap_angle(reference.heading - heading(bag.mocap_t)), 0.0, atol=1e-11
        )
        np.testing.assert_allclose(log.initial_pose[2], heading(bag.mocap_t[0]), atol=1e-11)
    assert log.reference.position_covariance[0].tolist() == [[0.04, 0.01], [0.01, 0.09]]


@pytest.fixture(scope="module")
def ros1_bag(tmp_path_factory) -> SyntheticBag:
    return write_synthetic_bag(tmp_path_factory.mktemp("errors"))


def _one_line_error(match: str, **kwargs) -> str:
    with pytest.raises(ValueError, match=match) as info:
        load_rosbag(**kwargs)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_swapped_topics_name_the_topic_and_the_allowed_type(ros1_bag: SyntheticBag) -> None:
    message = _one_line_error(
        r"odometry_topic='/imu/data' is sensor_msgs/msg/Imu; allowed: nav_msgs/msg/Odometry",
        path=ros1_bag.path,
        odometry_topic=IMU,
        imu_topic=ODOM,
        track_width_m=TRACK,
    )
    assert "topics of that type in the bag: /wheel/odom" in message


def test_wrong_type_missing_topic_and_empty_settings(ros1_bag: SyntheticBag) -> None:
    common = {"path": ros1_bag.path, "odometry_topic": ODOM, "track_width_m": TRACK}
    _one_line_error(
        r"navsat_topic='/chatter' is std_msgs/msg/String; allowed: sensor_msgs/msg/NavSatFix",
        navsat_topic=CHATTER,
        **common,
    )
    _one_line_error(
        r"reference_topic='/gps/fix' is sensor_msgs/msg/NavSatFix; allowed: nav_msgs/msg/Odometry"
        r" or geometry_msgs/msg/PoseStamped or geometry_msgs/msg/PoseWithCovarianceStamped",
        reference_topic=FIX,
        **common,
    )
    message = _one_line_error(
        r"magnetometer_topic='/mag' is not in the bag; its topics: /chatter \(std_msgs/msg/String\)",
        magnetometer_topic="/mag",
        **common,
    )
    assert "/imu/data (sensor_msgs/msg/Imu)" in message
    _one_line_error(
        r"odometry_topic is required", path=ros1_bag.path, odometry_topic=None, track_width_m=1
    )
    _one_line_error(r"track_width_m must be a positive number", **{**common, "track_width_m": None})
    _one_line_error(r"path is required", **{**common, "path": None})
    _one_line_error(
        r"give at most one reference, got navsat_topic, reference_topic",
        navsat_topic=FIX,
        reference_topic=MOCAP,
        **common,
    )
    _one_line_error(
        r"reference_frame must be 'external' with navsat_topic",
        navsat_topic=FIX,
        reference_frame="odometry",
        **common,
    )
    _one_line_error(r"needs imu_topic", compass_from_imu_orientation=True, **common)
    _one_line_error(
        r"imu_mount_yaw_pitch_roll_deg must be three finite angles",
        imu_topic=IMU,
        imu_mount_yaw_pitch_roll_deg=[90.0, 0.0],
        **common,
    )
    _one_line_error(
        r"holds 0 message\(s\) .* in the window start_s=30.0, end_s=40.0, need ≥ 2",
        start_s=30.0,
        end_s=40.0,
        **common,
    )


def test_missing_truncated_and_foreign_files(ros1_bag: SyntheticBag, tmp_path: Path) -> None:
    common = {"odometry_topic": ODOM, "track_width_m": TRACK}
    _one_line_error(r"no such bag file or ROS 2 bag folder", path=tmp_path / "none.bag", **common)
    truncated = tmp_path / "truncated.bag"
    truncated.write_bytes(ros1_bag.path.read_bytes()[: ros1_bag.path.stat().st_size // 2])
    _one_line_error(
        r"truncated.bag: not a readable ROS 1 or ROS 2 bag .*rosbag reindex",
        path=truncated,
        **common,
    )
    text = tmp_path / "notes.txt"
    text.write_text("not a bag\n")
    _one_line_error(r"notes.txt: not a readable ROS 1 or ROS 2 bag", path=text, **common)


def test_truncated_ros2_bag_is_a_one_line_error(tmp_path: Path) -> None:
    bag = write_synthetic_bag(tmp_path / "full", ros2=True)
    broken = tmp_path / "broken"
    shutil.copytree(bag.path, broken)
    (database,) = broken.glob("*.db3")
    database.write_bytes(database.read_bytes()[: database.stat().st_size // 3])
    _one_line_error(
        r"broken: not a readable ROS 1 or ROS 2 bag",
        path=broken,
        odometry_topic=ODOM,
        track_width_m=1,
    )


def test_reference_file_errors(ros1_bag: SyntheticBag, tmp_path: Path) -> None:
    common = {"path": ros1_bag.path, "odometry_topic": ODOM, "track_width_m": TRACK}
    _one_line_error(r"no such reference file", reference_file=tmp_path / "none.tum", **common)
    bad = tmp_path / "bad.csv"
    bad.write_text("time,x,y\n1,2,3\n")
    _one_line_error(
        r"bad.csv: CSV reference lacks the column\(s\) t; required: t, x, y",
        reference_file=bad,
        **common,
    )
    short = tmp_path / "short.tum"
    short.write_text("1700000001.0 1 2 0 0 0 0\n")
    _one_line_error(
        r"short.tum: TUM line 1 has 7 fields, expected 8", reference_file=short, **common
    )
    odd = tmp_path / "track.dat"
    odd.write_text("")
    _one_line_error(r"set reference_file_format to one of tum, csv", reference_file=odd, **common)
    outside = tmp_path / "outside.tum"
    outside.write_text("5.0 1 2 0 0 0 0 1\n6.0 1 2 0 0 0 0 1\n")  # not the bag's clock
    _one_line_error(
        r"fewer than 2 reference samples in the bag's time span", reference_file=outside, **common
    )


def test_generic_rosbag_config_takes_every_field_from_overrides(ros1_bag: SyntheticBag) -> None:
    overrides = [
        "dataset=rosbag",
        f"dataset.path={ros1_bag.path}",
        f"dataset.odometry_topic={ODOM}",
        f"dataset.imu_topic={IMU}",
        "dataset.magnetometer_topic=null",
        f"dataset.navsat_topic={FIX}",
        "dataset.reference_topic=null",
        "dataset.imu_mount_yaw_pitch_roll_deg=[90,0,180]",
        f"dataset.track_width_m={TRACK}",
        "dataset.compass_from_imu_orientation=true",
        "dataset.name=synthetic",
    ]
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        cfg = compose(config_name="config", overrides=overrides)
    name, loader = instantiate_dataset(cfg.dataset)
    configured = loader()
    direct = load(ros1_bag, navsat_topic=FIX, compass_from_imu_orientation=True)
    assert name == "synthetic"
    assert configured.meta == direct.meta
    for stream in direct.streams:
        np.testing.assert_array_equal(
            configured.streams[stream].values, direct.streams[stream].values
        )
    np.testing.assert_array_equal(configured.reference.position, direct.reference.position)


def test_generic_rosbag_config_without_required_fields_says_which(ros1_bag: SyntheticBag) -> None:
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        cfg = compose(
            config_name="config", overrides=["dataset=rosbag", f"dataset.path={ros1_bag.path}"]
        )
    _, loader = instantiate_dataset(cfg.dataset)
    with pytest.raises(ValueError, match=r"odometry_topic is required.*dataset.odometry_topic"):
        loader()


def test_saved_log_keeps_reference_covariance_and_frame(bag: SyntheticBag, tmp_path: Path) -> None:
    log = load(bag, navsat_topic=FIX, compass_from_imu_orientation=True)
    again = SensorLog.load(log.save(tmp_path / "bag.npz"))
    assert again.reference.frame == "external" and again.meta == log.meta
    np.testing.assert_array_equal(again.reference.position_covariance, bag.fix_covariance)
    np.testing.assert_array_equal(again.streams["compass"].values, log.streams["compass"].values)
    assert again.duration == pytest.approx(DURATION_S - 0.01, abs=1e-9)
