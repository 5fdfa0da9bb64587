"""SensorLog: the one interface between data (simulated or recorded) and estimators.

A :class:`SensorLog` holds, for K Monte Carlo runs that share one sensor timetable:

* ``streams``: per sensor a :class:`Stream` with its own timestamps ``t`` (N,) in float64 seconds,
  strictly increasing, and ``values`` (K, N, d). A sample that a run lost (dropout) is NaN in that
  run; a gap that all runs share (outage, a real log without data) is simply absent from ``t``.
  A log may lack any stream.
* ``initial_pose``: the pose (x [m], y [m], θ [rad]) the robot is *told* at the start. Schemes
  start from it, never from truth.
* ``nominal_track_width_m``: the track width b_nominal the robot's designer states; the true one
  is (1 + s_track) · b_nominal (docs/architecture.md §3).
* ``truth`` (optional, :class:`Truth`): what only metrics may look at.
* ``reference`` (optional, :class:`Reference`): a reference track for real logs (ground truth,
  GPS, motion capture, another estimator's output), in the log's own odometry frame or in an
  external frame (:data:`REFERENCE_FRAMES`).

Stream names and columns (SI units, body frame x forward, y left, z up; docs/architecture.md §3):

=============== ======================== ======= ===============================================
name            columns                  unit    meaning of one sample at time t
=============== ======================== ======= ===============================================
encoders        v_left, v_right          m/s     mean wheel rim speed over the sample interval
                                                 (tick count × tick length / interval), raw
gyro            omega_z                  rad/s   mean yaw rate over the sample interval, raw
accelerometer   a_x, a_y                 m/s²    mean body specific force over the interval, raw
magnetometer    b_x, b_y, b_z            T       body-frame magnetic field vector at t, raw
compass         heading                  rad     yaw from the horizontal field, CCW from world
                                                 x, wrapped to (-π, π], raw
=============== ======================== ======= ===============================================

"Raw" means before the calibration correction ``corrected = (1 + s) · raw + b`` of docs/architecture.md §3.
For interval sensors the interval is (t_prev − latency, t − latency], with t_prev the previous
timestamp of the timetable (the first sample covers one nominal period); ``Stream.attrs`` records
``rate_hz``, ``latency_s`` and ``averaging`` ("interval" or "instant").

On-disk format (one ``.npz`` file per log, no pickles; schema version :data:`SCHEMA_VERSION`):

* ``header``: a 0-d unicode array holding JSON ``{"format": "fusion_arch.sensorlog",
  "schema_version": 2, "runs": K, "streams": {name: {"columns": [...], "attrs": {...}}},
  "nominal_track_width_m": b, "meta": {...}, "has_truth": bool, "has_reference": bool,
  "truth_parameters": [...], "truth_parameter_tracks": [...], "reference_source": str,
  "reference_frame": "odometry" | "external"}``
* ``initial_pose`` (3,)
* ``stream.<name>.t`` (N,), ``stream.<name>.values`` (K, N, d)
* ``truth.<field>`` for each :class:`Truth` array field, ``truth.parameter.<name>`` (K,),
  ``truth.track.<name>`` (K, N_stream)
* ``reference.t``, ``reference.position`` (R, 2), optionally ``reference.heading`` (R,) and
  ``reference.position_covariance`` (R, 2, 2)

Version history: 1 — references without frame or covariance; 2 — ``reference_frame`` and
``reference.position_covariance``. Version 1 files still load; their reference gets the frame
``"odometry"``, which is how version 1 scored it (against the estimate without alignment).

Loading checks the format name and schema version, every required array, shapes and strictly
increasing timestamps, and raises :class:`SensorLogError` with a one-line message naming the
offending stream or array.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from fusion_arch.errors import LogError

SCHEMA_VERSION = 2
#: Every schema version :meth:`SensorLog.load` reads.
READABLE_SCHEMA_VERSIONS = (1, 2)
FORMAT_NAME = "fusion_arch.sensorlog"

#: Where a :class:`Reference` lives. ``"odometry"``: the log's own odometry frame — the same
#: origin and heading as the log's declared initial pose (e.g. ground truth the loader started the
#: log from), so estimate and reference compare without alignment. ``"external"``: another frame
#: (GPS east/north, a motion-capture room, another estimator's map frame), related to the
#: odometry frame by an unknown rigid transform that scoring estimates (metrics.align).
REFERENCE_FRAMES: tuple[str, ...] = ("odometry", "external")

#: Stream name -> (column names, unit): the stream names a SensorLog accepts. The project's own
#: streams are all here, so the results' columns (one ``implausible_<stream>`` per stream,
#: :mod:`fusion_arch.metrics.registry`) do not depend on which modules were imported first; a
#: user's new sensor module adds its own with :func:`register_stream`, and a log file declares the
#: columns and unit of every stream it holds.
STREAM_COLUMNS: dict[str, tuple[tuple[str, ...], str]] = {
    "encoders": (("v_left", "v_right"), "m/s"),
    "gyro": (("omega_z",), "rad/s"),
    "accelerometer": (("a_x", "a_y"), "m/s^2"),
    "magnetometer": (("b_x", "b_y", "b_z"), "T"),
    "compass": (("heading",), "rad"),
    "position_fix": (("x", "y"), "m"),  # fusion_arch.sensors.position_fix (GNSS/UWB-like)
}


def register_stream(name: str, columns: Sequence[str], unit: str) -> None:
    """Declare a stream kind (a sensor module calls this on import); idempotent, and a name may
    not be re-declared with other columns."""
    spec = (tuple(str(c) for c in columns), str(unit))
    if not name or not spec[0]:
        raise ValueError("a stream needs a name and at least one column")
    known = STREAM_COLUMNS.get(name)
    if known is not None and known != spec:
        raise ValueError(f"stream {name!r} is declared as {known}, not {spec}")
    STREAM_COLUMNS[name] = spec


#: The ten sensor parameters of the paper (docs/architecture.md §3), correction form, and the stream each
#: belongs to. Units: scale factors dimensionless, biases in the unit of their stream.
SENSOR_PARAMETERS: dict[str, str] = {
    "s_left": "encoders",
    "s_right": "encoders",
    "s_track": "encoders",
    "s_gyro": "gyro",
    "b_gyro": "gyro",
    "s_acc_x": "accelerometer",
    "b_acc_x": "accelerometer",
    "s_acc_y": "accelerometer",
    "b_acc_y": "accelerometer",
    "b_compass": "compass",
}


class SensorLogError(LogError):
    """A SensorLog (in memory or on disk) is malformed. The message is one line."""


def _fail(message: str) -> None:
    raise SensorLogError(message)


def _check_timestamps(where: str, t: np.ndarray) -> None:
    if t.ndim != 1:
        _fail(f"{where}: timestamps must be a 1-D array, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        _fail(f"{where}: timestamps must be finite")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        k = int(np.argmin(np.diff(t) > 0))
        _fail(
            f"{where}: timestamps must be strictly increasing "
            f"(t[{k}]={t[k]!r} is followed by t[{k + 1}]={t[k + 1]!r})"
        )


@dataclass(frozen=True)
class Stream:
    """One sensor's samples: ``t`` (N,) seconds, ``values`` (K, N, d), NaN marks a dropout."""

    t: np.ndarray
    values: np.ndarray
    attrs: Mapping[str, Any] = field(default_factory=dict)

    @property
    def runs(self) -> int:
        return int(self.values.shape[0])

    @property
    def valid(self) -> np.ndarray:
        """(K, N) bool: the sample exists in that run (no component is NaN)."""
        return np.all(np.isfinite(self.values), axis=-1)

    def validate(self, name: str) -> None:
        if name not in STREAM_COLUMNS:
            _fail(f"unknown stream {name!r}; allowed: {', '.join(STREAM_COLUMNS)}")
        columns, _ = STREAM_COLUMNS[name]
        _check_timestamps(f"stream {name!r}", np.asarray(self.t))
        v = np.asarray(self.values)
        if v.ndim != 3 or v.shape[1] != self.t.shape[0] or v.shape[2] != len(columns):
            _fail(
                f"stream {name!r}: values must have shape (K, {self.t.shape[0]}, {len(columns)})"
                f" for columns {columns}, got {v.shape}"
            )

    def select_runs(self, runs: Sequence[int] | np.ndarray) -> Stream:
        return replace(self, values=self.values[np.asarray(runs)])


@dataclass(frozen=True)
class Truth:
    """Ground truth, common to all K runs (the Monte Carlo varies the sensors, not the motion).

    Arrays on the truth timeline ``t`` (M,), the generator's integration grid (≥ 1 kHz). The
    robot moves with constant ``v[k]``, ``omega[k]`` over [t[k], t[k+1]) (zero-order hold), so
    cumulative distance and heading are exactly piecewise linear in t.

    * ``pose`` (M, 3): x [m], y [m], θ [rad] wrapped to (-π, π], at t[k].
    * ``v`` (M,) [m/s], ``omega`` (M,) [rad/s]: ground (true) body velocities over [t[k], t[k+1]).
    * ``accel_body`` (M, 2) [m/s²]: a_x = (v[k] − v[k−1]) / dt (the velocity step into t[k]),
      a_y = v[k] · omega[k].
    * ``wheel_v``, ``wheel_omega`` (M,): the body velocities the wheel rims imply; they equal
      ``v``, ``omega`` except where the wheels slip. Per run, the true rim speeds are
      wheel_v ∓ wheel_omega · b_true / 2 with b_true = (1 + s_track) · b_nominal.
    * ``magnetic_disturbance`` (M,) bool: the heading from the disturbed horizontal field differs
      from the undisturbed one by more than the scenario's threshold at the sensor position.
    * ``sensor_parameters``: name -> (K,) true correction parameters at the start
      (names of :data:`SENSOR_PARAMETERS`).
    * ``sensor_parameter_tracks``: name -> (K, N) the true value at every sample of the
      parameter's stream, for parameters that drift (bias instability).
    """

    t: np.ndarray
    pose: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    accel_body: np.ndarray
    wheel_v: np.ndarray
    wheel_omega: np.ndarray
    magnetic_disturbance: np.ndarray
    sensor_parameters: Mapping[str, np.ndarray] = field(default_factory=dict)
    sensor_parameter_tracks: Mapping[str, np.ndarray] = field(default_factory=dict)

    ARRAY_FIELDS = (
        "t",
        "pose",
        "v",
        "omega",
        "accel_body",
        "wheel_v",
        "wheel_omega",
        "magnetic_disturbance",
    )

    def validate(self) -> None:
        _check_timestamps("truth", np.asarray(self.t))
        m = self.t.shape[0]
        expected = {
            "pose": (m, 3),
            "v": (m,),
            "omega": (m,),
            "accel_body": (m, 2),
            "wheel_v": (m,),
            "wheel_omega": (m,),
            "magnetic_disturbance": (m,),
        }
        for name, shape in expected.items():
            got = np.shape(getattr(self, name))
            if got != shape:
                _fail(f"truth.{name}: expected shape {shape}, got {got}")

    def with_parameters(
        self,
        parameters: Mapping[str, np.ndarray],
        tracks: Mapping[str, np.ndarray] | None = None,
    ) -> Truth:
        return replace(
            self, sensor_parameters=dict(parameters), sensor_parameter_tracks=dict(tracks or {})
        )

    def select_runs(self, runs: np.ndarray) -> Truth:
        return replace(
            self,
            sensor_parameters={k: v[runs] for k, v in self.sensor_parameters.items()},
            sensor_parameter_tracks={k: v[runs] for k, v in self.sensor_parameter_tracks.items()},
        )

    def distance_travelled(self) -> float:
        """Ground path length [m] from t[0] to t[-1]."""
        return float(np.sum(np.abs(self.v[:-1]) * np.diff(self.t)))


@dataclass(frozen=True)
class Reference:
    """A reference track: of a real log (one track for every run) or of a simulation's own
    reference sensor (one track per run, e.g. simulated GPS fixes).

    * ``t`` (R,) [s] on the log's clock, strictly increasing;
    * ``position`` (R, 2) [m]: x, y (east, north for GPS) in the reference's frame; or (K, R, 2),
      one track per run on the common stamps ``t``, NaN where a run has no fix (dropout);
    * ``heading`` (R,) [rad] or None: yaw, CCW from the frame's x axis (None for GPS);
    * ``position_covariance`` (R, 2, 2) [m²] or None: covariance of each position, NaN where a
      sample states none (e.g. ``sensor_msgs/NavSatFix`` with ``COVARIANCE_TYPE_UNKNOWN``);
    * ``frame``: one of :data:`REFERENCE_FRAMES`; ``source``: what it is, for humans.
    """

    t: np.ndarray
    position: np.ndarray
    heading: np.ndarray | None = None
    source: str = ""
    position_covariance: np.ndarray | None = None
    frame: str = "external"

    @property
    def per_run(self) -> bool:
        """True when ``position`` holds one track per run (K, R, 2)."""
        return np.ndim(self.position) == 3

    def for_run(self, run: int) -> Reference:
        """Run ``run``'s track as a single (R', 2) reference: itself when shared by every run,
        else that run's fixes without its dropouts."""
        if not self.per_run:
            return self
        position = np.asarray(self.position[run])
        keep = np.all(np.isfinite(position), axis=1)
        return replace(
            self,
            t=self.t[keep],
            position=position[keep],
            heading=None if self.heading is None else self.heading[keep],
            position_covariance=(
                None if self.position_covariance is None else self.position_covariance[keep]
            ),
        )

    def select_runs(self, runs: np.ndarray) -> Reference:
        return replace(self, position=self.position[runs]) if self.per_run else self

    def validate(self) -> None:
        _check_timestamps("reference", np.asarray(self.t))
        n = self.t.shape[0]
        shape = np.shape(self.position)
        if shape != (n, 2) and not (len(shape) == 3 and shape[1:] == (n, 2)):
            _fail(f"reference.position: expected shape ({n}, 2) or (K, {n}, 2), got {shape}")
        if self.heading is not None and np.shape(self.heading) != self.t.shape:
            _fail(f"reference.heading: expected shape {self.t.shape}, got {np.shape(self.heading)}")
        if self.position_covariance is not None and np.shape(self.position_covariance) != (n, 2, 2):
            _fail(
                f"reference.position_covariance: expected shape ({n}, 2, 2),"
                f" got {np.shape(self.position_covariance)}"
            )
        if self.frame not in REFERENCE_FRAMES:
            _fail(f"reference.frame {self.frame!r} unknown; allowed: {', '.join(REFERENCE_FRAMES)}")


@dataclass(frozen=True)
class SensorLog:
    """Sensor streams of K runs on one timetable, plus what the robot is told and (optional) truth."""

    streams: Mapping[str, Stream]
    initial_pose: np.ndarray
    nominal_track_width_m: float
    truth: Truth | None = None
    reference: Reference | None = None
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.validate()

    # ------------------------------------------------------------------ checks and accessors
    def validate(self) -> None:
        if not self.streams:
            _fail(
                "the log holds no sensor stream; expected at least one of "
                + ", ".join(STREAM_COLUMNS)
            )
        runs = set()
        for name, stream in self.streams.items():
            stream.validate(name)
            runs.add(stream.runs)
        if len(runs) != 1:
            _fail(f"streams disagree on the number of runs K: {sorted(runs)}")
        if np.shape(self.initial_pose) != (3,):
            _fail(f"initial_pose must be (x, y, theta), got shape {np.shape(self.initial_pose)}")
        if not (np.isfinite(self.nominal_track_width_m) and self.nominal_track_width_m > 0):
            _fail(
                f"nominal_track_width_m must be a positive number of metres, got {self.nominal_track_width_m!r}"
            )
        if self.truth is not None:
            self.truth.validate()
            k = runs.pop()
            for pname, value in self.truth.sensor_parameters.items():
                if pname not in SENSOR_PARAMETERS:
                    _fail(
                        f"truth parameter {pname!r} unknown; allowed: {', '.join(SENSOR_PARAMETERS)}"
                    )
                if np.shape(value) != (k,):
                    _fail(
                        f"truth parameter {pname!r}: expected shape ({k},), got {np.shape(value)}"
                    )
            for pname, track in self.truth.sensor_parameter_tracks.items():
                owner = SENSOR_PARAMETERS.get(pname)
                if owner is None:
                    _fail(
                        f"truth parameter track {pname!r} unknown; allowed: {', '.join(SENSOR_PARAMETERS)}"
                    )
                if owner in self.streams and np.shape(track) != (k, self.streams[owner].t.shape[0]):
                    _fail(
                        f"truth parameter track {pname!r}: expected shape "
                        f"({k}, {self.streams[owner].t.shape[0]}) on stream {owner!r}, got {np.shape(track)}"
                    )
        if self.reference is not None:
            self.reference.validate()
            if self.reference.per_run and np.shape(self.reference.position)[0] != self.runs:
                _fail(
                    f"reference.position holds {np.shape(self.reference.position)[0]} tracks"
                    f" for {self.runs} runs"
                )

    @property
    def runs(self) -> int:
        return next(iter(self.streams.values())).runs

    @property
    def start_time(self) -> float:
        return float(min(s.t[0] for s in self.streams.values() if s.t.size))

    @property
    def end_time(self) -> float:
        return float(max(s.t[-1] for s in self.streams.values() if s.t.size))

    @property
    def duration(self) -> float:
        return self.end_time - self.start_time

    def has(self, name: str) -> bool:
        return name in self.streams and self.streams[name].t.size > 0

    def select_runs(self, runs: Iterable[int]) -> SensorLog:
        """The sub-log of the given run indices (positions along the K axis)."""
        idx = np.asarray(list(runs), dtype=np.intp)
        return replace(
            self,
            streams={n: s.select_runs(idx) for n, s in self.streams.items()},
            truth=None if self.truth is None else self.truth.select_runs(idx),
            reference=None if self.reference is None else self.reference.select_runs(idx),
            meta={
                **self.meta,
                "run_indices": [
                    int(np.asarray(self.meta.get("run_indices", range(self.runs)))[i]) for i in idx
                ],
            },
        )

    def without_truth(self) -> SensorLog:
        """The log as an estimator may see it."""
        return replace(self, truth=None)

    def summary(self) -> str:
        """A human-readable multi-line description."""
        lines = [
            f"SensorLog: {self.runs} run(s), {self.duration:.3f} s "
            f"[{self.start_time:.3f}, {self.end_time:.3f}] s",
        ]
        for key in ("scenario", "sensors", "seed"):
            if key in self.meta:
                lines.append(f"  {key}: {self.meta[key]}")
        pose = self.initial_pose
        lines.append(
            f"  initial pose: x={pose[0]:.3f} m, y={pose[1]:.3f} m, θ={np.degrees(pose[2]):.2f}°;"
            f" nominal track width {self.nominal_track_width_m:.4f} m"
        )
        for name, s in self.streams.items():
            columns, unit = STREAM_COLUMNS[name]
            n = s.t.size
            rate = (n - 1) / (s.t[-1] - s.t[0]) if n > 1 else float("nan")
            lost = 1.0 - float(np.mean(s.valid)) if n else 0.0
            gaps = int(np.sum(np.diff(s.t) > 1.5 / rate)) if n > 1 and np.isfinite(rate) else 0
            lines.append(
                f"  {name:<13} {n:7d} samples, {rate:8.2f} Hz mean, columns {','.join(columns)} [{unit}],"
                f" dropouts {100 * lost:.2f}%, gaps {gaps}"
            )
        if self.truth is not None:
            tr = self.truth
            end = tr.pose[-1]
            lines.append(
                f"  truth: {tr.t.size} samples at {(tr.t.size - 1) / (tr.t[-1] - tr.t[0]):.0f} Hz,"
                f" distance {tr.distance_travelled():.3f} m, end pose x={end[0]:.3f} m, y={end[1]:.3f} m,"
                f" θ={np.degrees(end[2]):.2f}°, magnetically disturbed {100 * np.mean(tr.magnetic_disturbance):.1f}% of the time"
            )
            if tr.sensor_parameters:
                stats = ", ".join(
                    f"{k}={np.mean(v):+.3g}±{np.std(v):.2g}"
                    for k, v in tr.sensor_parameters.items()
                )
                lines.append(f"  true sensor parameters (mean±std over runs): {stats}")
        if self.reference is not None:
            ref = self.reference
            lines.append(
                f"  reference: {ref.t.size} samples ({ref.source}), frame {ref.frame},"
                f" heading {'yes' if ref.heading is not None else 'no'},"
                f" covariance {'yes' if ref.position_covariance is not None else 'no'}"
            )
        return "\n".join(lines)

    # ------------------------------------------------------------------ persistence
    def save(self, path: str | os.PathLike[str], compress: bool = True) -> Path:
        """Write the log to one ``.npz`` file atomically (temporary file, then rename)."""
        path = Path(path)
        arrays: dict[str, np.ndarray] = {
            "initial_pose": np.asarray(self.initial_pose, dtype=np.float64)
        }
        header: dict[str, Any] = {
            "format": FORMAT_NAME,
            "schema_version": SCHEMA_VERSION,
            "runs": self.runs,
            "streams": {},
            "nominal_track_width_m": float(self.nominal_track_width_m),
            "meta": _jsonable(dict(self.meta)),
            "has_truth": self.truth is not None,
            "has_reference": self.reference is not None,
        }
        for name, s in self.streams.items():
            header["streams"][name] = {
                "columns": list(STREAM_COLUMNS[name][0]),
                "unit": STREAM_COLUMNS[name][1],
                "attrs": _jsonable(dict(s.attrs)),
            }
            arrays[f"stream.{name}.t"] = s.t
            arrays[f"stream.{name}.values"] = s.values
        if self.truth is not None:
            for fname in Truth.ARRAY_FIELDS:
                arrays[f"truth.{fname}"] = np.asarray(getattr(self.truth, fname))
            header["truth_parameters"] = list(self.truth.sensor_parameters)
            header["truth_parameter_tracks"] = list(self.truth.sensor_parameter_tracks)
            for pname, value in self.truth.sensor_parameters.items():
                arrays[f"truth.parameter.{pname}"] = np.asarray(value)
            for pname, value in self.truth.sensor_parameter_tracks.items():
                arrays[f"truth.track.{pname}"] = np.asarray(value)
        if self.reference is not None:
            arrays["reference.t"] = self.reference.t
            arrays["reference.position"] = self.reference.position
            if self.reference.heading is not None:
                arrays["reference.heading"] = self.reference.heading
            if self.reference.position_covariance is not None:
                arrays["reference.position_covariance"] = self.reference.position_covariance
            header["reference_source"] = self.reference.source
            header["reference_frame"] = self.reference.frame
        arrays["header"] = np.array(json.dumps(header, sort_keys=True))
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".npz")
        os.close(fd)
        try:
            (np.savez_compressed if compress else np.savez)(tmp, **arrays)
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual mode
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> SensorLog:
        """Read a log written by :meth:`save`; raise :class:`SensorLogError` on any defect."""
        path = Path(path)
        if not path.is_file():
            _fail(f"{path}: no such log file")
        try:
            archive = np.load(path, allow_pickle=False)
        except Exception as exc:  # zipfile/np errors: not a log at all
            _fail(f"{path}: not a fusion_arch SensorLog (.npz) file ({type(exc).__name__}: {exc})")
        with archive:
            data = {k: archive[k] for k in archive.files}
        return _from_arrays(data, str(path))


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def _from_arrays(data: Mapping[str, np.ndarray], where: str) -> SensorLog:
    def need(key: str, what: str) -> np.ndarray:
        if key not in data:
            _fail(f"{where}: {what} is missing (array {key!r})")
        return data[key]

    try:
        header = json.loads(str(need("header", "the header")[()]))
    except json.JSONDecodeError as exc:
        _fail(f"{where}: the header is not valid JSON ({exc.msg})")
    if header.get("format") != FORMAT_NAME:
        _fail(f"{where}: format {header.get('format')!r} is not {FORMAT_NAME!r}")
    version = header.get("schema_version")
    if version not in READABLE_SCHEMA_VERSIONS:
        _fail(
            f"{where}: schema version {version!r} is not supported; this fusion_arch reads"
            f" version {' and '.join(str(v) for v in READABLE_SCHEMA_VERSIONS)}"
        )
    streams = {}
    for name, spec in header.get("streams", {}).items():
        if name not in STREAM_COLUMNS and "columns" in spec and "unit" in spec:
            register_stream(name, spec["columns"], spec["unit"])  # a stream the file declares
        if name not in STREAM_COLUMNS:
            _fail(f"{where}: unknown stream {name!r}; allowed: {', '.join(STREAM_COLUMNS)}")
        t = need(f"stream.{name}.t", f"stream {name!r} timestamps")
        values = need(f"stream.{name}.values", f"stream {name!r} values")
        stream = Stream(t=t, values=values, attrs=spec.get("attrs", {}))
        try:
            stream.validate(name)
        except SensorLogError as exc:
            _fail(f"{where}: {exc}")
        streams[name] = stream
    truth = None
    if header.get("has_truth"):
        arrays = {f: need(f"truth.{f}", f"truth array {f!r}") for f in Truth.ARRAY_FIELDS}
        params = {
            p: need(f"truth.parameter.{p}", f"truth parameter {p!r}")
            for p in header.get("truth_parameters", [])
        }
        tracks = {
            p: need(f"truth.track.{p}", f"truth parameter track {p!r}")
            for p in header.get("truth_parameter_tracks", [])
        }
        truth = Truth(**arrays, sensor_parameters=params, sensor_parameter_tracks=tracks)
    reference = None
    if header.get("has_reference"):
        reference = Reference(
            t=need("reference.t", "reference timestamps"),
            position=need("reference.position", "reference positions"),
            heading=data.get("reference.heading"),
            source=header.get("reference_source", ""),
            position_covariance=data.get("reference.position_covariance"),
            # version 1 had no frame and scored its references unaligned: the odometry frame
            frame=header.get("reference_frame") if version >= 2 else "odometry",
        )
    try:
        return SensorLog(
            streams=streams,
            initial_pose=need("initial_pose", "the initial pose"),
            nominal_track_width_m=header.get("nominal_track_width_m", float("nan")),
            truth=truth,
            reference=reference,
            meta=header.get("meta", {}),
        )
    except SensorLogError as exc:
        _fail(f"{where}: {exc}")


def sample_intervals(t: np.ndarray, rate_hz: float) -> np.ndarray:
    """(N,) length [s] of the interval each sample of an interval sensor covers.

    Sample k covers (t_k − Δ_k, t_k] (shifted back by the stream's latency), with
    Δ_k = t_k − t_{k−1} when the previous timestamp is at most 1.5 nominal periods earlier, else one
    nominal period 1 / rate_hz (the first sample, and the first sample after an outage gap).
    """
    t = np.asarray(t, dtype=np.float64)
    period = 1.0 / float(rate_hz)
    delta = np.full(t.shape, period)
    if t.size > 1:
        d = np.diff(t)
        delta[1:] = np.where(d <= 1.5 * period, d, period)
    return delta
