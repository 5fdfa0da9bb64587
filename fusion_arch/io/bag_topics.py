"""Read the topics of a ROS 1 or ROS 2 bag by role, with one-line errors for bad input.

A *role* is what the loader uses a topic for (:data:`TOPIC_ROLES`): each accepts some message
types and turns one message into a row of floats. Reading goes through
``rosbags.highlevel.AnyReader`` (no ROS installation needed): a ROS 1 ``.bag`` file, or a ROS 2
bag directory (or its ``.db3`` / ``.mcap`` file). ROS 1 bags and ROS 2 bags of format 8 and later
carry their message definitions; older ROS 2 bags are read with the standard ROS 2 message
types (rosbags' ``Stores.LATEST``).

Stamps are the message ``header.stamp`` [ns] (when the data was measured, REP 103/ROS
``std_msgs/Header``), not the time the bag recorded it.

Every problem a user can cause — a missing or damaged bag, a topic that is not in it, a topic of
the wrong message type (for example two topics swapped), a topic without messages — is a
:class:`ValueError` with a one-line message naming the bag, the topic and what is allowed.
"""

from __future__ import annotations

import sqlite3
import struct
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fusion_arch.errors import LogError

__all__ = ["TOPIC_ROLES", "TopicRole", "TopicSamples", "read_topics"]


@dataclass(frozen=True)
class TopicRole:
    """What a topic is used for: its setting, the accepted message types and the row it gives."""

    setting: str
    msgtypes: tuple[str, ...]
    columns: tuple[str, ...]
    row: Callable[[Any], tuple[float, ...]]


@dataclass(frozen=True)
class TopicSamples:
    """The messages of one topic: header stamps (N,) [ns] and rows (N, d), in bag order."""

    topic: str
    msgtype: str
    stamps_ns: np.ndarray
    values: np.ndarray


def _odometry_row(msg: Any) -> tuple[float, ...]:
    twist = msg.twist.twist
    return (twist.linear.x, twist.angular.z)


def _imu_row(msg: Any) -> tuple[float, ...]:
    w, a, q = msg.angular_velocity, msg.linear_acceleration, msg.orientation
    return (w.x, w.y, w.z, a.x, a.y, a.z, q.x, q.y, q.z, q.w, msg.orientation_covariance[0])


def _magnetic_row(msg: Any) -> tuple[float, ...]:
    b = msg.magnetic_field
    return (b.x, b.y, b.z)


def _navsat_row(msg: Any) -> tuple[float, ...]:
    c = msg.position_covariance
    return (
        msg.status.status,
        msg.latitude,
        msg.longitude,
        msg.altitude,
        msg.position_covariance_type,
        c[0],
        c[1],
        c[3],
        c[4],
    )


def _pose_row(msg: Any) -> tuple[float, ...]:
    """Odometry and PoseWithCovarianceStamped carry ``pose.pose`` and a 6×6 row-major
    ``pose.covariance`` (x, y, z, rot x, rot y, rot z); PoseStamped carries ``pose`` only."""
    with_covariance = hasattr(msg.pose, "covariance")
    pose = msg.pose.pose if with_covariance else msg.pose
    p, q = pose.position, pose.orientation
    if with_covariance:
        c = msg.pose.covariance
        covariance = (c[0], c[1], c[6], c[7])
    else:
        covariance = (np.nan,) * 4
    return (p.x, p.y, q.x, q.y, q.z, q.w, *covariance)


#: Role -> what it accepts. Columns name the floats of a row.
TOPIC_ROLES: dict[str, TopicRole] = {
    "odometry": TopicRole(
        "odometry_topic", ("nav_msgs/msg/Odometry",), ("v", "omega"), _odometry_row
    ),
    "imu": TopicRole(
        "imu_topic",
        ("sensor_msgs/msg/Imu",),
        ("wx", "wy", "wz", "ax", "ay", "az", "qx", "qy", "qz", "qw", "orientation_cov0"),
        _imu_row,
    ),
    "magnetometer": TopicRole(
        "magnetometer_topic", ("sensor_msgs/msg/MagneticField",), ("bx", "by", "bz"), _magnetic_row
    ),
    "navsat": TopicRole(
        "navsat_topic",
        ("sensor_msgs/msg/NavSatFix",),
        ("status", "lat", "lon", "alt", "cov_type", "cov_ee", "cov_en", "cov_ne", "cov_nn"),
        _navsat_row,
    ),
    "reference": TopicRole(
        "reference_topic",
        (
            "nav_msgs/msg/Odometry",
            "geometry_msgs/msg/PoseStamped",
            "geometry_msgs/msg/PoseWithCovarianceStamped",
        ),
        ("x", "y", "qx", "qy", "qz", "qw", "cov_xx", "cov_xy", "cov_yx", "cov_yy"),
        _pose_row,
    ),
}


def _bag_errors() -> tuple[type[BaseException], ...]:
    from rosbags.highlevel import AnyReaderError
    from rosbags.rosbag1 import ReaderError as Reader1Error
    from rosbags.rosbag2 import ReaderError as Reader2Error
    from rosbags.serde import SerdeError

    return (
        AnyReaderError,
        Reader1Error,
        Reader2Error,
        SerdeError,
        struct.error,
        EOFError,
        OSError,
        sqlite3.DatabaseError,
    )


def _damaged(path: Path, exc: BaseException) -> LogError:
    reason = " ".join(str(exc).split()) or type(exc).__name__
    hint = (
        "; a truncated ROS 1 bag can be repaired with `rosbag reindex`"
        if path.suffix == ".bag" and "index" in reason.lower()
        else ""
    )
    return LogError(f"{path}: not a readable ROS 1 or ROS 2 bag ({reason}){hint}")


def _topic_list(types: Mapping[str, str]) -> str:
    return ", ".join(f"{topic} ({msgtype})" for topic, msgtype in sorted(types.items())) or "none"


def _check_topics(path: Path, wanted: Mapping[str, str], types: Mapping[str, str]) -> None:
    for role, topic in wanted.items():
        spec = TOPIC_ROLES[role]
        if topic not in types:
            raise LogError(
                f"{path}: {spec.setting}={topic!r} is not in the bag; its topics: {_topic_list(types)}"
            )
        if types[topic] not in spec.msgtypes:
            fitting = sorted(t for t, m in types.items() if m in spec.msgtypes)
            raise LogError(
                f"{path}: {spec.setting}={topic!r} is {types[topic]}; allowed:"
                f" {' or '.join(spec.msgtypes)} (topics of that type in the bag:"
                f" {', '.join(fitting) or 'none'})"
            )


def _default_typestore() -> Any:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.LATEST)


def read_topics(path: Path, wanted: Mapping[str, str]) -> dict[str, TopicSamples]:
    """Role -> :class:`TopicSamples` for ``wanted`` (role -> topic name; several roles may name
    the same topic). Raises a one-line :class:`ValueError` for any problem of the bag or topics."""
    from rosbags.highlevel import AnyReader

    for role in wanted:
        if role not in TOPIC_ROLES:
            raise LogError(f"unknown topic role {role!r}; allowed: {', '.join(TOPIC_ROLES)}")
    errors = _bag_errors()
    rows: dict[str, list[tuple[float, ...]]] = {role: [] for role in wanted}
    stamps: dict[str, list[int]] = {role: [] for role in wanted}
    roles_of: dict[str, list[str]] = {}
    for role, topic in wanted.items():
        roles_of.setdefault(topic, []).append(role)
    try:
        with AnyReader([path], default_typestore=_default_typestore()) as reader:
            found: dict[str, set[str]] = {}
            for connection in reader.connections:
                found.setdefault(connection.topic, set()).add(connection.msgtype)
            # a topic recorded with two message types shows both, and no role accepts that
            types = {topic: " | ".join(sorted(names)) for topic, names in found.items()}
            _check_topics(path, wanted, types)
            connections = [c for c in reader.connections if c.topic in roles_of]
            for connection, _, raw in reader.messages(connections=connections):
                msg = reader.deserialize(raw, connection.msgtype)
                stamp = msg.header.stamp
                stamp_ns = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
                for role in roles_of[connection.topic]:
                    stamps[role].append(stamp_ns)
                    rows[role].append(TOPIC_ROLES[role].row(msg))
    except errors as exc:
        raise _damaged(path, exc) from None
    out = {}
    for role, topic in wanted.items():
        spec = TOPIC_ROLES[role]
        if not rows[role]:
            raise LogError(f"{path}: {spec.setting}={topic!r} holds no messages")
        stamp_array = np.asarray(stamps[role], dtype=np.int64)
        if not np.any(stamp_array):
            raise LogError(
                f"{path}: {spec.setting}={topic!r} has header stamps that are all zero; the"
                " loader needs the time each message was measured"
            )
        out[role] = TopicSamples(
            topic=topic,
            msgtype=types[topic],
            stamps_ns=stamp_array,
            values=np.asarray(rows[role], dtype=np.float64).reshape(-1, len(spec.columns)),
        )
    return out
