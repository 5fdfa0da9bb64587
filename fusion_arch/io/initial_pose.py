"""The initial pose a recorded log declares: what the robot is told at the start (docs/architecture.md §2).

Schemes start from it and never see the reference, so a loader decides it once, from what a
robot would know at its start:

* a reference in the log's **odometry frame** (ground truth the log is scored against without
  alignment): the reference pose at the start — :func:`initial_pose_from_reference`;
* otherwise, with an electronic compass: position (0, 0) and the compass heading at the start —
  :func:`initial_heading_from_compass`, the first reading: an average over a window would be
  biased by any turn inside it — so that the compass, an absolute heading measurement, agrees
  with the frame the schemes estimate in;
* otherwise, if the IMU carries an orientation (and the loader is not told otherwise): position
  (0, 0) and the yaw of the IMU's first orientation, the world frame REP 145 gives an IMU's
  orientation and the one a ROS estimator fusing it starts in;
* otherwise (0, 0, 0): the log's own odometry frame, by definition.
"""

from __future__ import annotations

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.errors import LogError
from fusion_arch.log import Reference

__all__ = [
    "HEADING_BASELINE_M",
    "initial_heading_from_compass",
    "initial_pose_from_reference",
]

#: Distance [m] along a reference path without heading whose direction gives the initial heading.
HEADING_BASELINE_M = 0.3


def initial_pose_from_reference(reference: Reference, start_time: float) -> np.ndarray:
    """(x, y, θ) from the first reference sample at/after ``start_time``.

    θ is the reference heading there if the reference has one; else the direction of the path
    from that sample to the first later one at least :data:`HEADING_BASELINE_M` away.
    """
    after = np.flatnonzero(reference.t >= start_time)
    if after.size == 0:
        raise LogError(f"the reference ends before the first sensor time {start_time:g} s")
    first = int(after[0])
    origin = reference.position[first]
    if reference.heading is not None and np.isfinite(reference.heading[first]):
        return np.array([origin[0], origin[1], float(wrap_angle(reference.heading[first]))])
    distance = np.linalg.norm(reference.position[first:] - origin, axis=1)
    far = np.flatnonzero(distance >= HEADING_BASELINE_M)
    if far.size == 0:
        raise LogError(
            f"the reference never moves {HEADING_BASELINE_M} m from its start; no heading"
        )
    dx, dy = reference.position[first + int(far[0])] - origin
    return np.array([origin[0], origin[1], np.arctan2(dy, dx)])


def initial_heading_from_compass(heading: np.ndarray) -> float:
    """[rad] the first finite compass heading, wrapped to (−π, π]."""
    finite = np.flatnonzero(np.isfinite(np.asarray(heading, dtype=np.float64)))
    if finite.size == 0:
        raise LogError("the compass stream has no finite heading")
    return float(wrap_angle(heading[int(finite[0])]))
