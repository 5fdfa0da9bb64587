"""Reference tracks from files: TUM trajectories and CSV tables.

* **TUM** (``.tum``, ``.txt``; the format of the TUM RGB-D benchmark and of evo): one pose a
  line, ``t x y z qx qy qz qw`` separated by whitespace, ``#`` starts a comment. t [s], position
  [m], orientation a unit quaternion (x, y, z, w) of the body in the reference frame. The
  reference keeps x, y and the yaw of the quaternion (:func:`fusion_arch.io.frames.yaw_of_rotation`);
  z and tilt are dropped (planar scoring).
* **CSV** (``.csv``): comma separated with a header row naming the columns (``#`` lines are
  comments; other columns are ignored):

  ============================ ====== ==================================================
  column                       unit   meaning
  ============================ ====== ==================================================
  ``t``                        s      time of the sample (required)
  ``x``, ``y``                 m      position in the reference frame (required)
  ``yaw``                      rad    heading, CCW from the frame's x axis (optional)
  ``cov_xx, cov_xy, cov_yy``   m²     position covariance (optional; all three or none)
  ============================ ====== ==================================================

Times are in the clock of the log the reference belongs to; ``time_offset_s`` is subtracted
(a bag loader passes its t0, so a file stamped with the bag's header clock lines up with the
bag's relative times). Samples are sorted by time and exact repeats of a time dropped; a
non-finite value is an error naming its line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from fusion_arch.errors import LogError
from fusion_arch.io.frames import rotation_from_quaternion, yaw_of_rotation
from fusion_arch.log import REFERENCE_FRAMES, Reference

__all__ = ["REFERENCE_FILE_FORMATS", "load_reference_file"]

#: Accepted values of ``reference_file_format`` (None: from the file's extension).
REFERENCE_FILE_FORMATS: tuple[str, ...] = ("tum", "csv")
_EXTENSIONS = {".tum": "tum", ".txt": "tum", ".csv": "csv"}
CSV_REQUIRED = ("t", "x", "y")
CSV_COVARIANCE = ("cov_xx", "cov_xy", "cov_yy")


def _file_format(path: Path, file_format: str | None) -> str:
    if file_format is not None:
        if file_format not in REFERENCE_FILE_FORMATS:
            raise LogError(
                f"reference_file_format {file_format!r} unknown; allowed:"
                f" {', '.join(REFERENCE_FILE_FORMATS)} (or null: from the extension)"
            )
        return file_format
    if path.suffix.lower() not in _EXTENSIONS:
        raise LogError(
            f"{path}: cannot tell the reference file's format from its extension; set"
            f" reference_file_format to one of {', '.join(REFERENCE_FILE_FORMATS)}"
        )
    return _EXTENSIONS[path.suffix.lower()]


def _read_tum(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, None]:
    rows, lines = [], []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        fields = text.replace(",", " ").split()
        if len(fields) != 8:
            raise LogError(
                f"{path}: TUM line {number} has {len(fields)} fields, expected 8"
                " (t x y z qx qy qz qw)"
            )
        try:
            rows.append([float(v) for v in fields])
        except ValueError:
            raise LogError(f"{path}: TUM line {number} is not numeric") from None
        lines.append(number)
    if not rows:
        raise LogError(f"{path}: the TUM file holds no poses")
    data = np.asarray(rows)
    _check_finite(path, data, np.asarray(lines), "TUM line")
    yaw = yaw_of_rotation(rotation_from_quaternion(data[:, 4:8]))
    if not np.all(np.isfinite(yaw)):
        bad = int(np.flatnonzero(~np.isfinite(yaw))[0])
        raise LogError(f"{path}: TUM line {lines[bad]} has a zero quaternion")
    return data[:, 0], data[:, 1:3], yaw, None


def _read_csv(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    try:
        table = pd.read_csv(path, comment="#", skipinitialspace=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise LogError(
            f"{path}: not a CSV reference table ({' '.join(str(exc).split())})"
        ) from None
    table.columns = [str(c).strip() for c in table.columns]
    missing = [c for c in CSV_REQUIRED if c not in table.columns]
    if missing:
        raise LogError(
            f"{path}: CSV reference lacks the column(s) {', '.join(missing)}; required:"
            f" {', '.join(CSV_REQUIRED)}, optional: yaw, {', '.join(CSV_COVARIANCE)}"
        )
    covariance_columns = [c for c in CSV_COVARIANCE if c in table.columns]
    if covariance_columns and len(covariance_columns) != len(CSV_COVARIANCE):
        raise LogError(
            f"{path}: CSV reference has {', '.join(covariance_columns)} but not all of"
            f" {', '.join(CSV_COVARIANCE)}"
        )
    if table.empty:
        raise LogError(f"{path}: the CSV reference holds no rows")
    used = [*CSV_REQUIRED, *(["yaw"] if "yaw" in table.columns else []), *covariance_columns]
    data = table[used].apply(pd.to_numeric, errors="coerce").to_numpy(dtype=np.float64)
    # header on line 1 (comments aside): data row i is roughly line i + 2; name the row instead
    _check_finite(path, data, np.arange(1, data.shape[0] + 1), "CSV data row")
    heading = data[:, 3] if "yaw" in table.columns else None
    covariance = None
    if covariance_columns:
        xx, xy, yy = (data[:, used.index(c)] for c in CSV_COVARIANCE)
        covariance = np.stack([np.stack([xx, xy], -1), np.stack([xy, yy], -1)], axis=1)
    return data[:, 0], data[:, 1:3], heading, covariance


def _check_finite(path: Path, data: np.ndarray, lines: np.ndarray, what: str) -> None:
    finite = np.all(np.isfinite(data), axis=1)
    if not np.all(finite):
        raise LogError(
            f"{path}: {what} {int(lines[np.flatnonzero(~finite)[0]])} has a missing or"
            " non-finite value"
        )


def load_reference_file(
    path: Path,
    file_format: str | None = None,
    *,
    frame: str = "external",
    time_offset_s: float = 0.0,
) -> Reference:
    """A :class:`~fusion_arch.log.Reference` from a TUM or CSV file (see the module doc)."""
    if frame not in REFERENCE_FRAMES:
        raise LogError(f"reference_frame {frame!r} unknown; allowed: {', '.join(REFERENCE_FRAMES)}")
    if not path.is_file():
        raise LogError(f"{path}: no such reference file")
    kind = _file_format(path, file_format)
    t, position, heading, covariance = (_read_tum if kind == "tum" else _read_csv)(path)
    t = t - float(time_offset_s)
    order = np.argsort(t, kind="stable")
    keep = np.ones(t.size, dtype=bool)
    keep[1:] = np.diff(t[order]) > 0
    index = order[keep]
    if index.size < 2:
        raise LogError(f"{path}: a reference needs at least 2 samples at distinct times")
    return Reference(
        t=t[index],
        position=position[index],
        heading=None if heading is None else heading[index],
        source=f"{path.name} ({kind.upper()} file)",
        position_covariance=None if covariance is None else covariance[index],
        frame=frame,
    )
