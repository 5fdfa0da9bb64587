"""Rotations between a sensor's frame and the robot base frame, and yaw from an orientation.

Frames follow ROS REP 103 (right-handed; body x forward, y left, z up; world frames ENU) and
REP 105 (``base_link`` rigidly attached to the robot base). A sensor's mount is the static
transform base→sensor given as yaw, pitch, roll in degrees, the ``static_transform_publisher``
convention:

    R_base_sensor = R_z(yaw) · R_y(pitch) · R_x(roll),     v_base = R_base_sensor · v_sensor.

Quaternions are ROS ``geometry_msgs/Quaternion`` (x, y, z, w), Hamilton convention, and a unit
quaternion q is the rotation R(q) = R_world_sensor of the sensor frame in the world frame.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.errors import ConfigError

__all__ = [
    "rotation_base_from_sensor",
    "rotation_from_quaternion",
    "yaw_of_rotation",
]


def rotation_base_from_sensor(
    yaw_pitch_roll_deg: Sequence[float], what: str = "imu_mount_yaw_pitch_roll_deg"
) -> np.ndarray:
    """(3, 3) R_base_sensor = R_z(yaw)·R_y(pitch)·R_x(roll) of a static transform base→sensor.

    ``what`` names the setting in the error message of a malformed value.
    """
    angles = np.asarray(list(yaw_pitch_roll_deg) if yaw_pitch_roll_deg is not None else [])
    if angles.shape != (3,) or not np.all(np.isfinite(angles.astype(np.float64))):
        raise ConfigError(
            f"{what} must be three finite angles (yaw, pitch, roll) in degrees,"
            f" got {yaw_pitch_roll_deg!r}"
        )
    yaw, pitch, roll = np.radians(angles.astype(np.float64))
    cy, sy, cp, sp, cr, sr = (
        np.cos(yaw),
        np.sin(yaw),
        np.cos(pitch),
        np.sin(pitch),
        np.cos(roll),
        np.sin(roll),
    )
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def rotation_from_quaternion(quaternion_xyzw: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotation matrices of (N, 4) quaternions (x, y, z, w), normalised first.

    A quaternion of zero (or non-finite) norm gives a NaN matrix.
    """
    q = np.asarray(quaternion_xyzw, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != 4:
        raise ConfigError(f"quaternions must be (N, 4) as (x, y, z, w), got shape {q.shape}")
    norm = np.linalg.norm(q, axis=1)
    ok = np.isfinite(norm) & (norm > 0)
    q = np.where(ok[:, None], q / np.where(ok, norm, 1.0)[:, None], np.nan)
    x, y, z, w = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )


def yaw_of_rotation(rotation: np.ndarray) -> np.ndarray:
    """(...,) yaw [rad] of rotations (..., 3, 3): the z angle of the z-y-x Euler decomposition,
    atan2(R[1, 0], R[0, 0]) — the heading of the frame's x axis projected onto the world x-y
    plane, counter-clockwise from world x, wrapped to (−π, π]."""
    r = np.asarray(rotation, dtype=np.float64)
    return wrap_angle(np.arctan2(r[..., 1, 0], r[..., 0, 0]))
