"""Load a libRSF text dataset (e.g. "The Labyrinth Dataset", Indoor_UWB) into a SensorLog.

Format (libRSF ``datasets/Indoor_UWB/readme.txt``, T. Pfeifer, TU Chemnitz): one measurement a
line, whitespace separated, first token the type.

* ``odom2diff``: time [s], velocity of the *right* wheel [m/s], velocity of the *left* wheel
  [m/s], lateral velocity [m/s], distance between the wheels [m], then three variances. The
  loader builds the ``encoders`` stream (v_left, v_right) — note the swapped order — and takes
  the wheel distance (0.0785 m in Indoor_UWB, the same on every line) as
  ``nominal_track_width_m``. The lateral velocity and variances are ignored.
* ``range2``: UWB ranges, not used by this project; counted in ``meta['ignored_lines']``.
* ``point2`` (ground-truth file): time [s], x [m], y [m], then a zero covariance. These become
  the :class:`~fusion_arch.log.Reference` (``source='libRSF Indoor_UWB_GT'``) in the log's
  odometry frame (``frame='odometry'``): the log starts from the ground-truth pose, so estimate
  and ground truth compare without alignment (``metrics.align=auto`` → ``none``).

Times are kept as the file gives them (seconds from the dataset's start). Stream attrs:
``rate_hz`` = 1 / median interval, ``latency_s`` = 0, ``averaging`` = ``"instant"`` (the dataset
does not say how its wheel velocities are averaged). One run (K = 1).

Initial pose: the log declares no heading, so with a ground-truth file it is the position of the
first ground-truth sample at/after the first odometry time, and the heading of the displacement
from there to the first later ground-truth sample at least :data:`HEADING_BASELINE_M` (0.3 m)
away (the direction of the path over its first 0.3 m). Without ground truth it is (0, 0, 0).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from fusion_arch.errors import LogError
from fusion_arch.io.initial_pose import HEADING_BASELINE_M, initial_pose_from_reference
from fusion_arch.io.streams import median_rate_hz
from fusion_arch.log import Reference, SensorLog, Stream
from fusion_arch.paths import user_path

__all__ = ["HEADING_BASELINE_M", "REFERENCE_SOURCE", "initial_pose_from_reference", "load_librsf"]

REFERENCE_SOURCE = "libRSF Indoor_UWB_GT"


def _read_lines(path: Path) -> list[list[str]]:
    if not path.is_file():
        raise LogError(f"{path}: no such libRSF file")
    return [line.split() for line in path.read_text().splitlines() if line.strip()]


def _numbers(path: Path, rows: list[list[str]], kind: str, columns: int) -> np.ndarray:
    """(N, columns) float64 of the numeric fields after the type token of ``kind`` lines."""
    picked = [r[1:] for r in rows if r[0] == kind]
    if not picked:
        raise LogError(f"{path}: no {kind!r} lines (types found: {sorted({r[0] for r in rows})})")
    short = [i for i, r in enumerate(picked) if len(r) < columns]
    if short:
        raise LogError(
            f"{path}: {kind!r} line {short[0] + 1} has fewer than {columns} numeric fields"
        )
    try:
        return np.array([[float(x) for x in r[:columns]] for r in picked], dtype=np.float64)
    except ValueError as exc:
        raise LogError(f"{path}: {kind!r} line is not numeric ({exc})") from None


def _strictly_increasing(path: Path, t: np.ndarray, kind: str) -> None:
    if t.size < 2 or not np.all(np.diff(t) > 0):
        raise LogError(f"{path}: {kind!r} times must be ≥ 2 and strictly increasing")


def load_librsf(
    input_path: str | os.PathLike[str],
    ground_truth_path: str | os.PathLike[str] | None = None,
    *,
    start_s: float | None = None,
) -> SensorLog:
    """Read ``odom2diff`` odometry (and optional ``point2`` ground truth) as a one-run SensorLog.

    Relative paths are taken against the repository root. ``start_s`` drops odometry and ground
    truth before that time [s] (times are not re-zeroed).
    """
    source = user_path(input_path)
    rows = _read_lines(source)
    odom = _numbers(source, rows, "odom2diff", 5)
    t, v_right, v_left, wheel_distance = odom[:, 0], odom[:, 1], odom[:, 2], odom[:, 4]
    if not np.all(wheel_distance == wheel_distance[0]) or not wheel_distance[0] > 0:
        raise LogError(
            f"{source}: the wheel distance must be one positive value on every odom2diff line,"
            f" got {np.unique(wheel_distance).tolist()}"
        )
    keep = np.ones(t.shape, dtype=bool) if start_s is None else t >= float(start_s)
    t, v_left, v_right = t[keep], v_left[keep], v_right[keep]
    _strictly_increasing(source, t, "odom2diff")
    encoders = Stream(
        t=t,
        values=np.column_stack([v_left, v_right])[np.newaxis],
        attrs={"rate_hz": median_rate_hz(t), "latency_s": 0.0, "averaging": "instant"},
    )
    ignored: dict[str, int] = {}
    for r in rows:
        if r[0] != "odom2diff":
            ignored[r[0]] = ignored.get(r[0], 0) + 1
    meta = {
        "source": "librsf",
        "input_path": str(source),
        "ignored_lines": ignored,
        "start_s": start_s,
        "initial_pose_origin": "(0, 0, 0): no ground truth given",
    }
    reference = None
    initial_pose = np.zeros(3)
    if ground_truth_path is not None:
        truth_file = user_path(ground_truth_path)
        gt = _numbers(truth_file, _read_lines(truth_file), "point2", 3)
        if start_s is not None:
            gt = gt[gt[:, 0] >= float(start_s)]
        _strictly_increasing(truth_file, gt[:, 0], "point2")
        reference = Reference(
            t=gt[:, 0], position=gt[:, 1:3], source=REFERENCE_SOURCE, frame="odometry"
        )
        initial_pose = initial_pose_from_reference(reference, float(t[0]))
        meta["ground_truth_path"] = str(truth_file)
        meta["initial_pose_origin"] = (
            "position of the first ground-truth sample at/after the first odometry time; heading"
            f" of the ground-truth path over its first {HEADING_BASELINE_M} m (the log declares"
            " no heading)"
        )
    return SensorLog(
        streams={"encoders": encoders},
        initial_pose=initial_pose,
        nominal_track_width_m=float(wheel_distance[0]),
        reference=reference,
        meta=meta,
    )
