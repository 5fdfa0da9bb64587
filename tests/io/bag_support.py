"""A synthetic ROS bag written with rosbags from a known planar trajectory.

The robot drives v(t) = 0.5 + 0.2 sin(0.3 t) m/s, ω(t) = 0.1 + 0.3 sin(0.2 t) rad/s for 20 s,
so θ(t) = θ₀ + 0.1 t + 1.5 (1 − cos 0.2 t) exactly; its position is integrated on a 0.5 ms grid.
The world frame is ENU with the robot starting at (0, 0) at a datum near Chemnitz. Topics:

* ``/wheel/odom`` (nav_msgs/Odometry, 20 Hz): twist (v, ω), pose the true world pose;
* ``/imu/data`` (sensor_msgs/Imu, 50 Hz) of an IMU mounted rotated against the base (by
  default yaw 90°, roll 180°: upside down and turned): angular velocity, specific force
  (a_x = dv/dt, a_y = v ω, +g up) and orientation R_world_imu = R_z(θ) · R_base_imu, all in the
  IMU frame; mount rotations are built with scipy (intrinsic z-y'-x''), independent of the loader;
* ``/gps/fix`` (sensor_msgs/NavSatFix, 5 Hz): the position converted ENU → ECEF → WGS-84 by an
  iterative inverse written here (not the loader's forward code); fix 0 has STATUS_NO_FIX and
  fix 1 a NaN latitude (both must be skipped), fix 4 an unknown covariance;
* ``/mocap/pose`` (geometry_msgs/PoseStamped, 10 Hz): the pose in a motion-capture frame rotated
  by 30° and shifted by (2, −1) m against the world;
* ``/chatter`` (std_msgs/String): a topic of a type no role accepts.

No magnetometer unless asked: ``magnetometer=True`` adds ``/imu/mag`` (sensor_msgs/MagneticField,
25 Hz, in the IMU frame) of the field :data:`EARTH_FIELD_ENU_T`. Header stamps start at 1 700 000 000 s; bag record times lag them by 5 ms.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.typesys import Stores, get_typestore
from scipy.spatial.transform import Rotation

ODOM, IMU, FIX, MOCAP, CHATTER = "/wheel/odom", "/imu/data", "/gps/fix", "/mocap/pose", "/chatter"
MAG = "/imu/mag"
#: [T] east, north, up: a northern-hemisphere field (horizontal 20 µT to the north, dipping 66°)
EARTH_FIELD_ENU_T = np.array([0.0, 20e-6, -45e-6])
DURATION_S = 20.0
STAMP0_NS = 1_700_000_000 * 1_000_000_000
RECORD_DELAY_NS = 5_000_000
GRAVITY = 9.80665
DATUM = (50.8136, 12.9299, 310.0)  # latitude [deg], longitude [deg], height [m]
HEADING0 = 0.7  # rad
MOCAP_ROTATION_RAD = np.radians(30.0)
MOCAP_TRANSLATION_M = np.array([2.0, -1.0])
FIX_SIGMA_EN = (0.5, 0.8)  # m
A, F = 6_378_137.0, 1 / 298.257_223_563
E2 = F * (2 - F)


def speed(t: np.ndarray) -> np.ndarray:
    return 0.5 + 0.2 * np.sin(0.3 * t)


def yaw_rate(t: np.ndarray) -> np.ndarray:
    return 0.1 + 0.3 * np.sin(0.2 * t)


def heading(t: np.ndarray) -> np.ndarray:
    return HEADING0 + 0.1 * t + 1.5 * (1 - np.cos(0.2 * t))


def acceleration(t: np.ndarray) -> np.ndarray:
    return 0.06 * np.cos(0.3 * t)


_GRID = np.linspace(0.0, DURATION_S + 1.0, int((DURATION_S + 1.0) / 5e-4) + 1)


def _integrated_position() -> np.ndarray:
    step = np.diff(_GRID)
    vx, vy = speed(_GRID) * np.cos(heading(_GRID)), speed(_GRID) * np.sin(heading(_GRID))
    x = np.concatenate([[0.0], np.cumsum(0.5 * (vx[1:] + vx[:-1]) * step)])
    y = np.concatenate([[0.0], np.cumsum(0.5 * (vy[1:] + vy[:-1]) * step)])
    return np.stack([x, y], -1)


_POSITION = _integrated_position()


def position(t: np.ndarray) -> np.ndarray:
    """(N, 2) east, north [m] of the robot relative to its start."""
    return np.stack([np.interp(t, _GRID, _POSITION[:, i]) for i in (0, 1)], -1)


def mount_rotation(yaw_pitch_roll_deg) -> np.ndarray:
    return Rotation.from_euler("ZYX", yaw_pitch_roll_deg, degrees=True).as_matrix()


def _ecef_of_datum() -> tuple[np.ndarray, np.ndarray]:
    lat, lon, h = np.radians(DATUM[0]), np.radians(DATUM[1]), DATUM[2]
    n = A / np.sqrt(1 - E2 * np.sin(lat) ** 2)
    origin = np.array(
        [
            (n + h) * np.cos(lat) * np.cos(lon),
            (n + h) * np.cos(lat) * np.sin(lon),
            (n * (1 - E2) + h) * np.sin(lat),
        ]
    )
    east = np.array([-np.sin(lon), np.cos(lon), 0.0])
    north = np.array([-np.sin(lat) * np.cos(lon), -np.sin(lat) * np.sin(lon), np.cos(lat)])
    up = np.cross(east, north)
    return origin, np.stack([east, north, up])


def enu_to_geodetic(enu: np.ndarray) -> np.ndarray:
    """(N, 3) latitude [deg], longitude [deg], height [m] of ENU points at the datum
    (iterative inverse of the ellipsoid, converged to 1e-14 rad)."""
    origin, rows = _ecef_of_datum()
    ecef = origin + enu @ rows
    x, y, z = ecef.T
    lon = np.arctan2(y, x)
    p = np.hypot(x, y)
    lat = np.arctan2(z, p * (1 - E2))
    for _ in range(20):
        n = A / np.sqrt(1 - E2 * np.sin(lat) ** 2)
        h = p / np.cos(lat) - n
        lat = np.arctan2(z, p * (1 - E2 * n / (n + h)))
    n = A / np.sqrt(1 - E2 * np.sin(lat) ** 2)
    return np.stack([np.degrees(lat), np.degrees(lon), p / np.cos(lat) - n], -1)


@dataclass(frozen=True)
class SyntheticBag:
    """What the bag holds, in the loader's terms (times relative to the first sensor stamp)."""

    path: Path
    mount_yaw_pitch_roll_deg: tuple[float, float, float]
    odom_t: np.ndarray
    imu_t: np.ndarray
    fix_t: np.ndarray  # the valid fixes only
    fix_enu: np.ndarray  # (F, 2) expected east/north relative to the first valid fix
    fix_covariance: np.ndarray  # (F, 2, 2), NaN for the fix with unknown covariance
    mocap_t: np.ndarray
    mag_t: np.ndarray


def _header(types, stamp_ns: int, frame: str, ros1: bool):
    stamp = types["builtin_interfaces/msg/Time"](
        sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000
    )
    header = types["std_msgs/msg/Header"]
    if ros1:
        return header(seq=0, stamp=stamp, frame_id=frame)
    return header(stamp=stamp, frame_id=frame)


def _quaternion(types, matrix: np.ndarray):
    x, y, z, w = Rotation.from_matrix(matrix).as_quat()
    return types["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w)


def _vector(types, v) -> object:
    return types["geometry_msgs/msg/Vector3"](x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _yaw(theta: float) -> np.ndarray:
    return Rotation.from_euler("z", theta).as_matrix()


def field_in_base(t: np.ndarray) -> np.ndarray:
    """(N, 3) [T] the earth field in the (level) base frame: R_z(θ)ᵀ B_ENU."""
    theta = heading(t)
    c, s = np.cos(theta), np.sin(theta)
    bx, by, bz = EARTH_FIELD_ENU_T
    return np.stack([c * bx + s * by, -s * bx + c * by, np.full_like(theta, bz)], -1)


def _messages(types, ros1: bool, mount: np.ndarray, magnetometer: bool, orientationless: int):
    """(topic, msgtype, header stamp [ns], message) in time order; the first ``orientationless``
    IMU messages flag their orientation as absent (orientation_covariance[0] = −1)."""
    odom_t = np.arange(0.0, DURATION_S, 0.05)
    imu_t = 0.01 + np.arange(0.0, DURATION_S - 0.01, 0.02)
    fix_t = 0.1 + np.arange(0.0, DURATION_S - 0.1, 0.2)
    mocap_t = 0.03 + np.arange(0.0, DURATION_S - 0.03, 0.1)
    out = []
    point, pose_cls = types["geometry_msgs/msg/Point"], types["geometry_msgs/msg/Pose"]
    for t in odom_t:
        theta, (x, y) = float(heading(t)), position(np.array([t]))[0]
        pose = pose_cls(
            position=point(x=x, y=y, z=0.0), orientation=_quaternion(types, _yaw(theta))
        )
        twist = types["geometry_msgs/msg/Twist"](
            linear=_vector(types, (speed(t), 0, 0)), angular=_vector(types, (0, 0, yaw_rate(t)))
        )
        covariance = np.diag([0.01, 0.02, 1e3, 1e3, 1e3, 0.05]).ravel()
        msg = types["nav_msgs/msg/Odometry"](
            header=_header(types, STAMP0_NS + round(t * 1e9), "odom", ros1),
            child_frame_id="base_link",
            pose=types["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=covariance),
            twist=types["geometry_msgs/msg/TwistWithCovariance"](
                twist=twist, covariance=covariance
            ),
        )
        out.append((ODOM, "nav_msgs/msg/Odometry", t, msg))
    for i, t in enumerate(imu_t):
        orientation_covariance = np.full(9, 1e-3)
        if i < orientationless:
            orientation_covariance[0] = -1.0
        omega_base = np.array([0.0, 0.0, yaw_rate(t)])
        force_base = np.array([acceleration(t), speed(t) * yaw_rate(t), GRAVITY])
        msg = types["sensor_msgs/msg/Imu"](
            header=_header(types, STAMP0_NS + round(t * 1e9), "imu_link", ros1),
            orientation=_quaternion(types, _yaw(float(heading(t))) @ mount),
            orientation_covariance=orientation_covariance,
            angular_velocity=_vector(types, mount.T @ omega_base),
            angular_velocity_covariance=np.zeros(9),
            linear_acceleration=_vector(types, mount.T @ force_base),
            linear_acceleration_covariance=np.zeros(9),
        )
        out.append((IMU, "sensor_msgs/msg/Imu", t, msg))
    geodetic = enu_to_geodetic(np.column_stack([position(fix_t), np.zeros(fix_t.size)]))
    status = types["sensor_msgs/msg/NavSatStatus"]
    for i, t in enumerate(fix_t):
        lat, lon, alt = geodetic[i]
        covariance = np.array(
            [FIX_SIGMA_EN[0] ** 2, 0.1, 0.0, 0.1, FIX_SIGMA_EN[1] ** 2, 0.0, 0.0, 0.0, 4.0]
        )
        msg = types["sensor_msgs/msg/NavSatFix"](
            header=_header(types, STAMP0_NS + round(t * 1e9), "gps", ros1),
            status=status(status=-1 if i == 0 else 0, service=1),
            latitude=np.nan if i == 1 else lat,
            longitude=lon,
            altitude=alt,
            position_covariance=covariance,
            position_covariance_type=0 if i == 4 else 3,
        )
        out.append((FIX, "sensor_msgs/msg/NavSatFix", t, msg))
    c, s = np.cos(MOCAP_ROTATION_RAD), np.sin(MOCAP_ROTATION_RAD)
    for t in mocap_t:
        x, y = np.array([[c, -s], [s, c]]) @ position(np.array([t]))[0] + MOCAP_TRANSLATION_M
        theta = float(heading(t)) + MOCAP_ROTATION_RAD
        pose = pose_cls(
            position=point(x=x, y=y, z=0.0), orientation=_quaternion(types, _yaw(theta))
        )
        msg = types["geometry_msgs/msg/PoseStamped"](
            header=_header(types, STAMP0_NS + round(t * 1e9), "mocap", ros1), pose=pose
        )
        out.append((MOCAP, "geometry_msgs/msg/PoseStamped", t, msg))
    out.append((CHATTER, "std_msgs/msg/String", 1.0, types["std_msgs/msg/String"](data="hello")))
    mag_t = 0.02 + np.arange(0.0, DURATION_S - 0.02, 0.04) if magnetometer else np.zeros(0)
    for t in mag_t:
        msg = types["sensor_msgs/msg/MagneticField"](
            header=_header(types, STAMP0_NS + round(t * 1e9), "imu_link", ros1),
            magnetic_field=_vector(types, mount.T @ field_in_base(np.array([t]))[0]),
            magnetic_field_covariance=np.zeros(9),
        )
        out.append((MAG, "sensor_msgs/msg/MagneticField", t, msg))
    out.sort(key=lambda item: item[2])
    times = {"odom": odom_t, "imu": imu_t, "fix": fix_t, "mocap": mocap_t, "mag": mag_t}
    return out, times


def write_synthetic_bag(
    folder: Path,
    *,
    ros2: bool = False,
    mount_yaw_pitch_roll_deg: tuple[float, float, float] = (90.0, 0.0, 180.0),
    magnetometer: bool = False,
    orientationless: int = 0,
) -> SyntheticBag:
    """Write the bag (ROS 1 ``synthetic.bag`` or ROS 2 folder ``synthetic_ros2``) into ``folder``."""
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import Writer as Writer2

    store = get_typestore(Stores.ROS2_HUMBLE if ros2 else Stores.ROS1_NOETIC)
    mount = mount_rotation(mount_yaw_pitch_roll_deg)
    messages, times = _messages(store.types, not ros2, mount, magnetometer, orientationless)
    path = folder / ("synthetic_ros2" if ros2 else "synthetic.bag")
    writer = Writer2(path, version=9) if ros2 else Writer1(path)
    serialize = store.serialize_cdr if ros2 else store.serialize_ros1
    with writer:
        connections = {}
        for topic, msgtype, t, msg in messages:
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, msgtype, typestore=store)
            stamp = STAMP0_NS + round(t * 1e9) + RECORD_DELAY_NS
            writer.write(connections[topic], stamp, serialize(msg, msgtype))
    valid = np.arange(times["fix"].size) >= 2
    fix_t = times["fix"][valid]
    origin = position(fix_t[:1])[0]
    covariance = np.tile(
        np.array([[FIX_SIGMA_EN[0] ** 2, 0.1], [0.1, FIX_SIGMA_EN[1] ** 2]]), (fix_t.size, 1, 1)
    )
    covariance[4 - 2] = np.nan
    return SyntheticBag(
        path=path,
        mount_yaw_pitch_roll_deg=mount_yaw_pitch_roll_deg,
        odom_t=times["odom"],
        imu_t=times["imu"],
        fix_t=fix_t,
        fix_enu=position(fix_t) - origin,
        fix_covariance=covariance,
        mocap_t=times["mocap"],
        mag_t=times["mag"],
    )
