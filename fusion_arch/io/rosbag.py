"""Load a recorded ROS bag (ROS 1 or ROS 2) into a :class:`~fusion_arch.log.SensorLog`.

Topics are read by role (:mod:`fusion_arch.io.bag_topics`, through ``rosbags``, no ROS needed);
every topic name, mounting and the track width come from the caller (``conf/dataset/rosbag.yaml``),
nothing is assumed about a particular robot. Frames follow ROS REP 103 (body x forward, y left,
z up; world ENU) and REP 105 (``base_link``). Mounts are static transforms base→sensor as yaw,
pitch, roll in degrees (:func:`fusion_arch.io.frames.rotation_base_from_sensor`):
v_base = R_base_sensor · v_sensor.

Streams (one run, K = 1; docs/architecture.md §3 units):

* ``encoders`` (v_left, v_right) [m/s] from ``odometry_topic`` (``nav_msgs/Odometry``): the
  *controller's* odometry twist v = ``twist.linear.x``, ω = ``twist.angular.z`` mapped back to
  wheel rim speeds v_L = v − ω·b/2, v_R = v + ω·b/2 with b = ``track_width_m`` (the nominal track
  width). These are not raw encoder ticks: the controller has already applied its own wheel
  radius and separation, so dead reckoning on this stream with b reproduces the controller's
  twist exactly.
* ``gyro`` (omega_z) [rad/s] from ``imu_topic`` (``sensor_msgs/Imu``): ``angular_velocity``
  rotated into the base frame by ``imu_mount_yaw_pitch_roll_deg``, its z component.
* ``accelerometer`` (a_x, a_y) [m/s²]: ``linear_acceleration`` rotated the same way, x and y.
  The message is specific force *including* gravity; on a level base gravity lies along z, so a
  level robot at rest reads ≈ 0 in x/y (a tilted one sees g·sin(tilt) there).
  ``gravity_m_per_s2`` is recorded in ``meta`` for consumers; nothing is subtracted.
* ``compass`` (heading) [rad], only with ``compass_from_imu_orientation: true``: the yaw of the
  *base* frame from the IMU's orientation quaternion q = R_world_imu after removing the mount,
  R_world_base = R_world_imu · R_base_imuᵀ, heading = atan2(R[1,0], R[0,0]) wrapped to (−π, π].
  The orientation is taken as an ENU-type one (REP 103 and REP 145: world frame x east, y north,
  z up, relative to magnetic north), so 0 is (magnetic) east, CCW positive; REP 145 also allows
  NED-type IMUs, whose orientation must be converted to ENU (by the driver) before this applies.
  **An AHRS yaw is not a raw compass**: it is the output of the IMU's own filter (gyro-smoothed,
  so consecutive readings are correlated, not white), its reference may be magnetic north
  (declination not removed) or, for an IMU without magnetometer, wherever it was switched on,
  and near iron (vehicles, rebar) it is deflected for as long as the disturbance lasts.
  Messages whose ``orientation_covariance[0]`` is −1 (the message's "no orientation" flag) or
  whose quaternion has zero norm are skipped.
* ``magnetometer`` (b_x, b_y, b_z) [T] from ``magnetometer_topic``
  (``sensor_msgs/MagneticField``): ``magnetic_field`` rotated into the base frame by
  ``magnetometer_mount_yaw_pitch_roll_deg`` (None: the IMU's mount, the usual case of a 9-axis
  IMU).

Reference (at most one of these; :class:`~fusion_arch.log.Reference`):

* ``navsat_topic`` (``sensor_msgs/NavSatFix``): local east/north [m] in the tangent plane at the
  first valid fix of the loaded window (WGS-84 → ECEF → ENU, :mod:`fusion_arch.io.geodesy`);
  fixes with ``status.status`` < 0 (``STATUS_NO_FIX``) or non-finite latitude/longitude are
  skipped (counted in ``meta``); a non-finite altitude is taken as the origin's. The east/north
  block of ``position_covariance`` is kept per fix (NaN where ``position_covariance_type`` is
  ``COVARIANCE_TYPE_UNKNOWN``). Frame ``"external"``: ENU is not the odometry frame. The antenna
  lever arm is not removed (it is not in the message).
* ``reference_topic`` (``nav_msgs/Odometry``, ``geometry_msgs/PoseStamped`` or
  ``PoseWithCovarianceStamped``): x, y, the yaw of the orientation, and the x/y block of the pose
  covariance (None when the topic gives none or only zeros). Frame ``reference_frame``.
* ``reference_file``: a TUM or CSV file (:mod:`fusion_arch.io.reference_files`) stamped in the
  bag's header clock [s]. Frame ``reference_frame``.

Times: the message *header* stamps in float64 seconds relative to t0, the earliest header stamp
of the sensor topics (t0 in ``meta['t0_s']``; absolute = t + t0), sorted; exact repeats of a
stamp are dropped (counts in ``meta['duplicate_stamps_dropped']``). ``start_s`` / ``end_s`` crop
streams and reference on these relative times (inclusive) without re-zeroing them.

Initial pose (:mod:`fusion_arch.io.initial_pose`): from the reference if it is in the odometry
frame; else (0, 0, compass heading at the start) with a compass; else, when the IMU carries an
orientation and ``initial_heading_from_imu_orientation`` (the default), (0, 0, the yaw of its first
orientation): REP 145 puts an IMU's orientation in a world frame, and a ROS estimator that fuses
it starts its odometry frame there (robot_localization with the IMU's yaw in ``imu0_config``,
as in its own test of the Jackal bag shipped here), so the estimate and such a reference share a
frame. Only that first reading is used: without the compass, later orientations are not read.
Else (0, 0, 0), the log's own odometry frame.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fusion_arch.errors import LogError
from fusion_arch.io.bag_topics import TOPIC_ROLES, TopicSamples, read_topics
from fusion_arch.io.frames import (
    rotation_base_from_sensor,
    rotation_from_quaternion,
    yaw_of_rotation,
)
from fusion_arch.io.geodesy import geodetic_to_enu
from fusion_arch.io.initial_pose import initial_heading_from_compass, initial_pose_from_reference
from fusion_arch.io.reference_files import load_reference_file
from fusion_arch.io.streams import crop, instant_stream, median_rate_hz, sorted_unique
from fusion_arch.log import REFERENCE_FRAMES, Reference, SensorLog, Stream
from fusion_arch.paths import user_path

__all__ = ["load_rosbag", "median_rate_hz", "rotation_base_from_imu"]

#: Sensor roles whose earliest stamp defines t0 (a reference does not move the clock's zero).
SENSOR_ROLES = ("odometry", "imu", "magnetometer")


def rotation_base_from_imu(yaw_pitch_roll_deg: Sequence[float]) -> np.ndarray:
    """(3, 3) R_base_imu = R_z(yaw)·R_y(pitch)·R_x(roll) of a static transform base→imu."""
    return rotation_base_from_sensor(yaw_pitch_roll_deg, "imu_mount_yaw_pitch_roll_deg")


def _topic_setting(value: Any, setting: str) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or not value.strip():
        raise LogError(f"{setting} must be a topic name such as '/odom' or null, got {value!r}")
    return value


def _check_settings(
    odometry_topic: Any,
    track_width_m: Any,
    reference_frame: str,
    start_s: float | None,
    end_s: float | None,
) -> float:
    if odometry_topic is None:
        raise LogError(
            "odometry_topic is required: the nav_msgs/Odometry topic of the wheel odometry"
            " (dataset.odometry_topic=…)"
        )
    try:
        track = float(track_width_m)
    except (TypeError, ValueError):
        track = float("nan")
    if not (np.isfinite(track) and track > 0):
        raise LogError(
            "track_width_m must be a positive number of metres, the robot's nominal wheel"
            f" separation (dataset.track_width_m=…), got {track_width_m!r}"
        )
    if reference_frame not in REFERENCE_FRAMES:
        raise LogError(
            f"reference_frame {reference_frame!r} unknown; allowed: {', '.join(REFERENCE_FRAMES)}"
        )
    if start_s is not None and end_s is not None and not float(end_s) > float(start_s):
        raise LogError(f"end_s={end_s!r} must be later than start_s={start_s!r}")
    return track


def _bag_path(path: Any) -> Path:
    if path is None or (isinstance(path, str) and not path.strip()):
        raise LogError("path is required: a ROS 1 .bag file or a ROS 2 bag folder (dataset.path=…)")
    bag = user_path(path)
    if not bag.exists():
        raise LogError(f"{bag}: no such bag file or ROS 2 bag folder")
    return bag


def _imu_streams(
    imu: TopicSamples,
    t0_ns: int,
    rotation: np.ndarray,
    compass: bool,
    window: tuple[float | None, float | None],
) -> tuple[dict[str, Stream], dict[str, Any]]:
    t, rows, duplicates = sorted_unique(imu.stamps_ns, imu.values, t0_ns)
    t, rows = crop(t, rows, *window)
    gyro_base = rows[:, 0:3] @ rotation.T
    accel_base = rows[:, 3:6] @ rotation.T
    streams = {
        "gyro": instant_stream(t, gyro_base[:, 2:3]),
        "accelerometer": instant_stream(t, accel_base[:, 0:2]),
    }
    meta: dict[str, Any] = {"duplicates": duplicates}
    world_imu = rotation_from_quaternion(rows[:, 6:10])
    heading = yaw_of_rotation(world_imu @ rotation.T)
    usable = (rows[:, 10] != -1.0) & np.isfinite(heading)
    first = int(np.flatnonzero(usable)[0]) if usable.any() else None
    meta["initial_orientation"] = (
        None if first is None else (float(heading[first]), float(t[first]))
    )
    if compass:
        if np.count_nonzero(usable) < 2:
            raise LogError(
                f"imu_topic={imu.topic!r} has {np.count_nonzero(usable)} message(s) with an"
                " orientation (orientation_covariance[0] = -1 or a zero quaternion marks none);"
                " the compass needs ≥ 2: set compass_from_imu_orientation=false"
            )
        streams["compass"] = instant_stream(t[usable], heading[usable, None])
        meta["compass_samples_without_orientation"] = int(np.count_nonzero(~usable))
    return streams, meta


def _magnetometer_stream(
    samples: TopicSamples,
    t0_ns: int,
    rotation: np.ndarray,
    window: tuple[float | None, float | None],
) -> tuple[Stream, int]:
    t, rows, duplicates = sorted_unique(samples.stamps_ns, samples.values, t0_ns)
    t, rows = crop(t, rows, *window)
    return instant_stream(t, rows @ rotation.T), duplicates


def _navsat_reference(
    samples: TopicSamples, t0_ns: int, window: tuple[float | None, float | None]
) -> tuple[Reference, dict[str, Any]]:
    t, rows, duplicates = sorted_unique(samples.stamps_ns, samples.values, t0_ns)
    t, rows = crop(t, rows, *window)
    status, lat, lon, alt = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3]
    valid = (status >= 0) & np.isfinite(lat) & np.isfinite(lon)
    if np.count_nonzero(valid) < 2:
        raise LogError(
            f"navsat_topic={samples.topic!r} has {np.count_nonzero(valid)} valid fix(es) in the"
            " loaded window (status ≥ 0, finite latitude/longitude); a reference needs ≥ 2"
        )
    t, rows = t[valid], rows[valid]
    lat, lon, alt = rows[:, 1], rows[:, 2], rows[:, 3]
    origin_alt = float(alt[0]) if np.isfinite(alt[0]) else 0.0
    alt = np.where(np.isfinite(alt), alt, origin_alt)
    origin = (float(lat[0]), float(lon[0]), origin_alt)
    enu = geodetic_to_enu(lat, lon, alt, origin)
    unknown = rows[:, 4] == 0  # NavSatFix.COVARIANCE_TYPE_UNKNOWN
    ee, en, ne, nn = rows[:, 5], rows[:, 6], rows[:, 7], rows[:, 8]
    covariance = np.stack([np.stack([ee, en], -1), np.stack([ne, nn], -1)], axis=1)
    covariance[unknown] = np.nan
    reference = Reference(
        t=t,
        position=enu[:, :2],
        source=f"{samples.topic} (sensor_msgs/NavSatFix, east/north at the first valid fix)",
        position_covariance=covariance,
        frame="external",
    )
    meta = {
        "navsat_origin_lat_lon_alt": list(origin),
        "navsat_fixes_skipped": int(np.count_nonzero(~valid)),
        "duplicates": duplicates,
    }
    return reference, meta


def _pose_reference(
    samples: TopicSamples, t0_ns: int, frame: str, window: tuple[float | None, float | None]
) -> tuple[Reference, dict[str, Any]]:
    t, rows, duplicates = sorted_unique(samples.stamps_ns, samples.values, t0_ns)
    t, rows = crop(t, rows, *window)
    heading = yaw_of_rotation(rotation_from_quaternion(rows[:, 2:6]))
    finite = np.all(np.isfinite(rows[:, 0:2]), axis=1) & np.isfinite(heading)
    t, rows, heading = t[finite], rows[finite], heading[finite]
    if t.size < 2:
        raise LogError(
            f"reference_topic={samples.topic!r} has {t.size} finite pose(s) in the loaded"
            " window; a reference needs ≥ 2"
        )
    cov = rows[:, 6:10]
    covariance = None
    if np.any(np.isfinite(cov) & (cov != 0)):
        covariance = cov.reshape(-1, 2, 2)
    reference = Reference(
        t=t,
        position=rows[:, 0:2].copy(),
        heading=heading,
        source=f"{samples.topic} ({samples.msgtype})",
        position_covariance=covariance,
        frame=frame,
    )
    return reference, {"duplicates": duplicates, "reference_poses_not_finite": int(np.sum(~finite))}


def _wanted_topics(
    odometry_topic: str,
    imu_topic: str | None,
    magnetometer_topic: str | None,
    navsat_topic: str | None,
    reference_topic: str | None,
) -> dict[str, str]:
    wanted = {"odometry": odometry_topic}
    for role, topic in (
        ("imu", imu_topic),
        ("magnetometer", magnetometer_topic),
        ("navsat", navsat_topic),
        ("reference", reference_topic),
    ):
        if topic is not None:
            wanted[role] = topic
    return wanted


def _check_reference_choice(
    navsat_topic: str | None,
    reference_topic: str | None,
    reference_file: Any,
    reference_frame: str,
    compass: bool,
    imu_topic: str | None,
) -> None:
    given = [
        name
        for name, value in (
            ("navsat_topic", navsat_topic),
            ("reference_topic", reference_topic),
            ("reference_file", reference_file),
        )
        if value is not None
    ]
    if len(given) > 1:
        raise LogError(
            f"give at most one reference, got {', '.join(given)}; allowed: navsat_topic,"
            " reference_topic or reference_file"
        )
    if navsat_topic is not None and reference_frame != "external":
        raise LogError(
            "a NavSatFix reference is in east/north coordinates, not in the odometry frame:"
            " reference_frame must be 'external' with navsat_topic"
        )
    if compass and imu_topic is None:
        raise LogError("compass_from_imu_orientation=true needs imu_topic (a sensor_msgs/Imu)")


def load_rosbag(
    path: str | os.PathLike[str] | None,
    *,
    odometry_topic: str | None,
    track_width_m: float | None,
    imu_topic: str | None = None,
    magnetometer_topic: str | None = None,
    navsat_topic: str | None = None,
    reference_topic: str | None = None,
    reference_file: str | os.PathLike[str] | None = None,
    reference_file_format: str | None = None,
    reference_frame: str = "external",
    imu_mount_yaw_pitch_roll_deg: Sequence[float] = (0.0, 0.0, 0.0),
    magnetometer_mount_yaw_pitch_roll_deg: Sequence[float] | None = None,
    compass_from_imu_orientation: bool = False,
    initial_heading_from_imu_orientation: bool = True,
    gravity_m_per_s2: float = 9.80665,
    start_s: float | None = None,
    end_s: float | None = None,
) -> SensorLog:
    """Read a ROS 1 / ROS 2 bag as a one-run SensorLog with an optional reference (module doc).

    ``path``: a ROS 1 ``.bag`` file or a ROS 2 bag folder (or its ``.db3``/``.mcap`` file),
    ``~`` expanded, relative to the working directory; the dataset configs name shipped logs
    through the ``${data:…}`` resolver (:mod:`fusion_arch.paths`). Topic settings are names or
    None (not recorded). Bad input raises a one-line :class:`ValueError`.
    """
    topics = {
        role: _topic_setting(value, TOPIC_ROLES[role].setting)
        for role, value in (
            ("odometry", odometry_topic),
            ("imu", imu_topic),
            ("magnetometer", magnetometer_topic),
            ("navsat", navsat_topic),
            ("reference", reference_topic),
        )
    }
    track = _check_settings(topics["odometry"], track_width_m, reference_frame, start_s, end_s)
    compass = bool(compass_from_imu_orientation)
    _check_reference_choice(
        topics["navsat"],
        topics["reference"],
        reference_file,
        reference_frame,
        compass,
        topics["imu"],
    )
    imu_rotation = rotation_base_from_imu(imu_mount_yaw_pitch_roll_deg)
    mag_mount = (
        imu_mount_yaw_pitch_roll_deg
        if magnetometer_mount_yaw_pitch_roll_deg is None
        else magnetometer_mount_yaw_pitch_roll_deg
    )
    mag_rotation = rotation_base_from_sensor(mag_mount, "magnetometer_mount_yaw_pitch_roll_deg")
    bag = _bag_path(path)
    wanted = _wanted_topics(
        topics["odometry"],
        topics["imu"],
        topics["magnetometer"],
        topics["navsat"],
        topics["reference"],
    )
    samples = read_topics(bag, wanted)
    t0_ns = int(min(int(samples[r].stamps_ns.min()) for r in SENSOR_ROLES if r in samples))
    window = (start_s, end_s)
    meta: dict[str, Any] = {
        "source": "rosbag",
        "path": str(bag),
        **{TOPIC_ROLES[r].setting: topics[r] for r in TOPIC_ROLES},
        "t0_s": t0_ns * 1e-9,
        "t0_ns": t0_ns,
        "imu_mount_yaw_pitch_roll_deg": [float(a) for a in imu_mount_yaw_pitch_roll_deg],
        "gravity_m_per_s2": float(gravity_m_per_s2),
        "encoders_origin": "controller odometry twist (v, omega) mapped to wheel speeds with"
        " the nominal track width; not raw encoder ticks",
        "accelerometer_gravity": "included (specific force); ~0 in x/y when level",
        "compass_from_imu_orientation": compass,
        "start_s": start_s,
        "end_s": end_s,
    }
    duplicates: dict[str, int] = {}
    orientation: tuple[float, float] | None = None  # (yaw [rad], its time [s]) of the first

    t_odom, odom, duplicates["odometry"] = sorted_unique(
        samples["odometry"].stamps_ns, samples["odometry"].values, t0_ns
    )
    v, omega = odom[:, 0], odom[:, 1]
    wheels = np.column_stack([v - omega * track / 2.0, v + omega * track / 2.0])
    t_odom, wheels = crop(t_odom, wheels, *window)
    _enough(bag, "odometry_topic", topics["odometry"], t_odom, window)
    streams: dict[str, Stream] = {"encoders": instant_stream(t_odom, wheels)}

    if "imu" in samples:
        _enough(
            bag, "imu_topic", topics["imu"], _window_times(samples["imu"], t0_ns, window), window
        )
        imu_streams, imu_meta = _imu_streams(samples["imu"], t0_ns, imu_rotation, compass, window)
        streams.update(imu_streams)
        duplicates["imu"] = imu_meta.pop("duplicates")
        orientation = imu_meta.pop("initial_orientation")
        meta.update(imu_meta)
    if "magnetometer" in samples:
        mag = samples["magnetometer"]
        _enough(bag, "magnetometer_topic", mag.topic, _window_times(mag, t0_ns, window), window)
        streams["magnetometer"], duplicates["magnetometer"] = _magnetometer_stream(
            mag, t0_ns, mag_rotation, window
        )
        meta["magnetometer_mount_yaw_pitch_roll_deg"] = [float(a) for a in mag_mount]

    reference, reference_meta = _reference(
        samples, t0_ns, reference_file, reference_file_format, reference_frame, window
    )
    if reference is not None:
        duplicates["reference"] = reference_meta.pop("duplicates", 0)
        meta.update(reference_meta)
        meta["reference_frame"] = reference.frame
    meta["duplicate_stamps_dropped"] = duplicates
    if not initial_heading_from_imu_orientation:
        orientation = None
    meta["initial_heading_from_imu_orientation"] = bool(initial_heading_from_imu_orientation)
    initial_pose, meta["initial_pose_origin"] = _initial_pose(
        streams, reference, None if orientation is None else orientation[0]
    )
    if orientation is not None and meta["initial_pose_origin"] == _ORIENTATION_ORIGIN:
        meta["initial_heading_time_s"] = orientation[1]  # may be after the log's first stamp
    return SensorLog(
        streams=streams,
        initial_pose=initial_pose,
        nominal_track_width_m=track,
        reference=reference,
        meta=meta,
    )


def _window_times(
    samples: TopicSamples, t0_ns: int, window: tuple[float | None, float | None]
) -> np.ndarray:
    t, _, _ = sorted_unique(samples.stamps_ns, samples.values[:, :0], t0_ns)
    return crop(t, t, *window)[0]


def _enough(
    bag: Path,
    setting: str,
    topic: str | None,
    t: np.ndarray,
    window: tuple[float | None, float | None],
) -> None:
    if t.size < 2:
        where = (
            f" in the window start_s={window[0]!r}, end_s={window[1]!r}"
            if window != (None, None)
            else ""
        )
        raise LogError(
            f"{bag}: {setting}={topic!r} holds {t.size} message(s) at distinct stamps{where},"
            " need ≥ 2"
        )


def _reference(
    samples: dict[str, TopicSamples],
    t0_ns: int,
    reference_file: Any,
    reference_file_format: str | None,
    frame: str,
    window: tuple[float | None, float | None],
) -> tuple[Reference | None, dict[str, Any]]:
    if "navsat" in samples:
        return _navsat_reference(samples["navsat"], t0_ns, window)
    if "reference" in samples:
        return _pose_reference(samples["reference"], t0_ns, frame, window)
    if reference_file is not None:
        file = user_path(reference_file)
        full = load_reference_file(
            file, reference_file_format, frame=frame, time_offset_s=t0_ns * 1e-9
        )
        keep = np.ones(full.t.shape, dtype=bool)
        if window[0] is not None:
            keep &= full.t >= float(window[0])
        if window[1] is not None:
            keep &= full.t <= float(window[1])
        span = _sensor_span_s(samples, t0_ns)
        if np.count_nonzero(keep & (full.t >= span[0]) & (full.t <= span[1])) < 2:
            raise LogError(
                f"{file}: fewer than 2 reference samples in the bag's time span (file times"
                f" {full.t[0] + t0_ns * 1e-9:.3f}–{full.t[-1] + t0_ns * 1e-9:.3f} s, bag"
                f" {span[0] + t0_ns * 1e-9:.3f}–{span[1] + t0_ns * 1e-9:.3f} s: the file must be"
                " stamped in the bag's header clock)"
            )
        reference = Reference(
            t=full.t[keep],
            position=full.position[keep],
            heading=None if full.heading is None else full.heading[keep],
            source=full.source,
            position_covariance=None
            if full.position_covariance is None
            else full.position_covariance[keep],
            frame=full.frame,
        )
        return reference, {"reference_file": str(file)}
    return None, {}


def _sensor_span_s(samples: dict[str, TopicSamples], t0_ns: int) -> tuple[float, float]:
    """[s] first and last stamp of the sensor topics, relative to t0."""
    first = min(int(samples[r].stamps_ns.min()) for r in SENSOR_ROLES if r in samples)
    last = max(int(samples[r].stamps_ns.max()) for r in SENSOR_ROLES if r in samples)
    return (first - t0_ns) * 1e-9, (last - t0_ns) * 1e-9


#: ``meta["initial_pose_origin"]`` of a log started at the IMU's first orientation
_ORIENTATION_ORIGIN = (
    "position (0, 0); heading the IMU's first orientation (its world frame, REP 145)"
)


def _initial_pose(
    streams: dict[str, Stream], reference: Reference | None, orientation_heading: float | None
) -> tuple[np.ndarray, str]:
    start = float(min(s.t[0] for s in streams.values()))
    if reference is not None and reference.frame == "odometry":
        pose = initial_pose_from_reference(reference, start)
        return pose, "the reference pose at the start (reference in the odometry frame)"
    if "compass" in streams:
        compass = streams["compass"]
        heading = initial_heading_from_compass(compass.values[0, :, 0])
        return np.array([0.0, 0.0, heading]), "position (0, 0); heading the first compass reading"
    if orientation_heading is not None:
        return np.array([0.0, 0.0, orientation_heading]), _ORIENTATION_ORIGIN
    return np.zeros(3), "(0, 0, 0) by definition: the log's own odometry frame"
