"""Time series of one job for the report's figures: the content of ``series.npz``.

Run 0 unless stated; every array float64.

* ``truth_t`` (M,), ``truth_pose`` (M, 3): truth decimated to at most ``decimate_hz`` (the first
  truth sample of every 1/decimate_hz bin, plus the last sample).
* ``est_t`` (T,), ``est_pose`` (T, 3): the run-0 estimate as the scheme output it.
* ``dr_pose`` (T, 3): run-0 dead reckoning (encoders only, nominal parameters) at ``est_t``
  (linear interpolation of the nav-grid solution, heading along its unwrapped value); NaN if the
  log has no encoders.
* ``nav_t`` (J,), ``heading_encoder`` / ``heading_gyro`` (J,): run-0 headings integrated from the
  encoder yaw rate alone and from the gyro alone on the navigation grid, unwrapped [rad], from
  the initial heading; ``rate_encoder`` / ``rate_gyro`` (J,) the yaw rates [rad/s] (NaN where the
  sensor has no data; an unavailable step adds nothing to the heading). The parameters are the
  *nominal* ones (all corrections zero): the sensor suite and its priors are not available here
  (every shipped grade has zero-mean priors, so this equals the prior mean for them).
* ``compass_t`` (C,), ``compass_heading`` (C,) raw run-0 compass heading [rad] (nominal bias 0),
  ``compass_accepted`` (C,) 1.0/0.0, ``field_strength_T`` (C,) ‖B‖ of the run-0 magnetometer
  sample nearest each compass time (NaN if none within 1.5 magnetometer periods, as the gate).
* ``update_t`` (U,), ``nees_mean`` (U,) mean over the runs of the pose NEES (finite values),
  ``nees_runs`` () the number of runs K.
* ``param_mean`` (U, 10), ``param_std_runs`` (U, 10): mean and sample standard deviation
  (ddof = 1; NaN for K = 1) over runs of estimated − true parameters, the true value being that
  of the last sample of the parameter's stream at or before the update time (drift tracks), else
  the constant; NaN for a parameter the truth does not hold.
"""

from __future__ import annotations

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.estimate import Estimate
from fusion_arch.log import SENSOR_PARAMETERS, SensorLog, Truth
from fusion_arch.metrics.compass import compass_stream_index
from fusion_arch.metrics.consistency import finite_mean, pose_nees
from fusion_arch.nav import initial_state, preintegrate, propagate, step_increments, zero_parameters
from fusion_arch.nav.parameters import PARAMETER_NAMES
from fusion_arch.schemes.baselines import without_inertial

#: The keys every series.npz holds, from the estimate and the log's own sensors (shared with the
#: reference-log series, :mod:`fusion_arch.metrics.reference_series`).
ESTIMATE_SENSOR_KEYS: tuple[str, ...] = (
    "est_t",
    "est_pose",
    "dr_pose",
    "nav_t",
    "heading_encoder",
    "heading_gyro",
    "rate_encoder",
    "rate_gyro",
    "compass_t",
    "compass_heading",
    "compass_accepted",
    "field_strength_T",
)

#: The keys of series.npz, in the order of this docstring.
SERIES_KEYS: tuple[str, ...] = (
    "truth_t",
    "truth_pose",
    *ESTIMATE_SENSOR_KEYS,
    "update_t",
    "nees_mean",
    "nees_runs",
    "param_mean",
    "param_std_runs",
)

__all__ = [
    "ESTIMATE_SENSOR_KEYS",
    "SERIES_KEYS",
    "SeriesMerger",
    "compass_series",
    "decimation_indices",
    "job_series",
    "navigation_series",
]


def decimation_indices(t: np.ndarray, rate_hz: float) -> np.ndarray:
    """Indices of the first sample of each 1/rate_hz bin of ``t`` plus the last sample."""
    if not (np.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"decimate_hz must be a positive number of hertz, got {rate_hz!r}")
    t = np.asarray(t, dtype=np.float64)
    if t.size == 0:
        return np.zeros(0, dtype=np.intp)
    bins = np.floor((t - t[0]) * rate_hz + 1e-9).astype(np.int64)
    first = np.flatnonzero(np.concatenate([[True], np.diff(bins) > 0]))
    return np.unique(np.append(first, t.size - 1))


def _interp_pose(t: np.ndarray, grid_t: np.ndarray, poses: np.ndarray) -> np.ndarray:
    heading = np.unwrap(poses[:, 2])
    return np.stack(
        [
            np.interp(t, grid_t, poses[:, 0]),
            np.interp(t, grid_t, poses[:, 1]),
            wrap_angle(np.interp(t, grid_t, heading)),
        ],
        axis=-1,
    )


def navigation_series(log: SensorLog, est_t: np.ndarray) -> dict[str, np.ndarray]:
    """``nav_t``, ``heading_encoder``/``heading_gyro``, ``rate_encoder``/``rate_gyro`` and
    ``dr_pose`` of run 0 (module doc); needs no truth."""
    first = log.select_runs([0]).without_truth()
    inputs = preintegrate(first, compiled=False)  # numpy: a report loads no numba
    nominal = zero_parameters(1)
    inc = step_increments(inputs, nominal)
    theta0 = float(log.initial_pose[2])
    enc_ok, gyro_ok = inputs.encoder_available[0], inputs.gyro_available[0]
    enc_rate = np.where(enc_ok, inc.encoder_rate[0], np.nan)
    gyro_rate = np.where(gyro_ok, inc.gyro_increment[0] / inputs.dt, np.nan)
    out = {
        "nav_t": inputs.time.copy(),
        "heading_encoder": theta0
        + np.cumsum(np.where(enc_ok, inc.encoder_rate[0] * inputs.dt, 0.0)),
        "heading_gyro": theta0 + np.cumsum(np.where(gyro_ok, inc.gyro_increment[0], 0.0)),
        "rate_encoder": enc_rate,
        "rate_gyro": gyro_rate,
    }
    if log.has("encoders"):
        odometry = without_inertial(inputs)
        states = propagate(initial_state(log.initial_pose, 1), odometry, nominal).states[0, :, :3]
        grid_t = np.concatenate([[inputs.start_time], inputs.time])
        poses = np.concatenate([initial_state(log.initial_pose, 1)[:, :3], states])
        out["dr_pose"] = _interp_pose(est_t, grid_t, poses)
    else:
        out["dr_pose"] = np.full((est_t.size, 3), np.nan)
    return out


def compass_series(log: SensorLog, estimate: Estimate) -> dict[str, np.ndarray]:
    """``compass_t``, ``compass_heading``, ``compass_accepted`` and ``field_strength_T`` of run 0
    (module doc); needs no truth."""
    t = np.asarray(estimate.compass_t, dtype=np.float64)
    idx = compass_stream_index(log, t)
    heading = np.full(t.size, np.nan) if idx is None else log.streams["compass"].values[0, idx, 0]
    strength = np.full(t.size, np.nan)
    if t.size and log.has("magnetometer"):
        mag = log.streams["magnetometer"]
        period = 1.0 / float(mag.attrs["rate_hz"]) if "rate_hz" in mag.attrs else np.inf
        right = np.clip(np.searchsorted(mag.t, t), 0, mag.t.size - 1)
        left = np.clip(right - 1, 0, mag.t.size - 1)
        near = np.where(np.abs(mag.t[left] - t) <= np.abs(mag.t[right] - t), left, right)
        field = mag.values[0, near]
        close = np.abs(mag.t[near] - t) <= 1.5 * period
        strength = np.where(close, np.sqrt(np.sum(field * field, axis=-1)), np.nan)
    accepted = np.asarray(estimate.compass_accepted, dtype=np.float64)
    return {
        "compass_t": t.copy(),
        "compass_heading": np.asarray(heading, dtype=np.float64).copy(),
        "compass_accepted": accepted[0].copy() if accepted.shape[0] else np.zeros(t.size),
        "field_strength_T": strength,
    }


def _true_parameters_at(log: SensorLog, truth: Truth, t: np.ndarray, runs: int) -> np.ndarray:
    """(K, U, 10) true parameters at times t (drift track: last sample at or before t)."""
    out = np.full((runs, t.size, len(PARAMETER_NAMES)), np.nan)
    for i, name in enumerate(PARAMETER_NAMES):
        track = truth.sensor_parameter_tracks.get(name)
        owner = SENSOR_PARAMETERS[name]
        if track is not None and log.has(owner) and np.shape(track)[-1] > 0:
            stream_t = log.streams[owner].t
            k = np.clip(np.searchsorted(stream_t, t, side="right") - 1, 0, stream_t.size - 1)
            out[:, :, i] = np.asarray(track, dtype=np.float64)[:, k]
        elif name in truth.sensor_parameters:
            out[:, :, i] = np.asarray(truth.sensor_parameters[name], dtype=np.float64)[:, None]
    return out


def _parameter_series(log: SensorLog, truth: Truth, estimate: Estimate) -> dict[str, np.ndarray]:
    k, u = estimate.runs, estimate.update_t.size
    error = estimate.parameters - _true_parameters_at(log, truth, estimate.update_t, k)
    mean = finite_mean(np.moveaxis(error, 0, -1), axis=-1) if u else np.zeros((0, 10))
    if k > 1 and u:
        finite = np.isfinite(error)
        count = finite.sum(axis=0)
        centred = np.where(finite, error - mean[None], 0.0)
        std = np.where(
            count > 1, np.sqrt(np.sum(centred**2, axis=0) / np.maximum(count - 1, 1)), np.nan
        )
    else:
        std = np.full((u, len(PARAMETER_NAMES)), np.nan)
    return {"param_mean": mean.reshape(u, len(PARAMETER_NAMES)), "param_std_runs": std}


def job_series(
    log: SensorLog,
    estimate: Estimate,
    decimate_hz: float = 20.0,
    nees: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """The arrays of ``series.npz`` for one job (keys :data:`SERIES_KEYS`; see the module doc);
    ``nees``: the (K, U) pose NEES (:func:`~fusion_arch.metrics.consistency.pose_nees`), if the
    caller has it already."""
    truth = log.truth
    if truth is None:
        raise ValueError("job_series needs a log with truth (simulated); this log has none")
    if estimate.runs != log.runs:
        raise ValueError(f"estimate has {estimate.runs} runs but the log has K={log.runs}")
    keep = decimation_indices(truth.t, decimate_hz)
    est_t = np.asarray(estimate.t, dtype=np.float64)
    if nees is None:
        _, nees = pose_nees(log, estimate)
    update_t = np.asarray(estimate.update_t, dtype=np.float64).copy()
    series: dict[str, np.ndarray] = {
        "truth_t": truth.t[keep].astype(np.float64),
        "truth_pose": truth.pose[keep].astype(np.float64),
        "est_t": est_t.copy(),
        "est_pose": np.asarray(estimate.pose[0], dtype=np.float64).copy(),
        **navigation_series(log, est_t),
        **compass_series(log, estimate),
        "update_t": update_t,
        "nees_mean": finite_mean(nees, axis=0) if nees.size else np.zeros(update_t.size),
        "nees_runs": np.array(float(estimate.runs)),
        **_parameter_series(log, truth, estimate),
    }
    return {key: np.asarray(series[key], dtype=np.float64) for key in SERIES_KEYS}


def _finite_statistics(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Count, mean and sum of squared deviations over axis 0 of the finite entries."""
    finite = np.isfinite(values)
    count = finite.sum(axis=0)
    mean = finite_mean(np.moveaxis(values, 0, -1), axis=-1) if values.shape[0] else count * np.nan
    centred = np.where(finite, values - np.where(np.isfinite(mean), mean, 0.0)[None], 0.0)
    return count, mean, np.sum(centred**2, axis=0)


def _merge_statistics(
    a: tuple[np.ndarray, np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray, np.ndarray]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Chan, Golub & LeVeque's pairwise update of (count, mean, M2)."""
    na, ma, sa = a
    nb, mb, sb = b
    n = na + nb
    with np.errstate(invalid="ignore", divide="ignore"):
        delta = np.where(nb > 0, np.nan_to_num(mb), 0.0) - np.where(na > 0, np.nan_to_num(ma), 0.0)
        weight = np.where(n > 0, nb / np.maximum(n, 1), 0.0)
        mean = np.where(na > 0, np.nan_to_num(ma), 0.0) + delta * weight
        m2 = sa + sb + delta**2 * np.where(n > 0, na * nb / np.maximum(n, 1), 0.0)
    return n, np.where(n > 0, mean, np.nan), m2


class SeriesMerger:
    """:func:`job_series` of a job whose runs were estimated in chunks.

    Run-0 series come from the first chunk (it holds run 0); the means over runs (``nees_mean``,
    ``param_mean``) and ``param_std_runs`` are merged from per-chunk counts, means and sums of
    squares (Chan et al. 1979), equal to the one-batch values up to rounding. One chunk gives
    exactly :func:`job_series`.
    """

    def __init__(self, decimate_hz: float = 20.0) -> None:
        self.decimate_hz = decimate_hz
        self.first: dict[str, np.ndarray] | None = None
        self.runs = 0
        self.nees: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.params: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def add(
        self,
        log: SensorLog,
        estimate: Estimate,
        nees: np.ndarray | None = None,
    ) -> None:
        """Add a chunk; ``nees``: its (K, U) pose NEES, if the caller has it already."""
        truth = log.truth
        if truth is None:
            raise ValueError("SeriesMerger needs a log with truth (simulated); this log has none")
        if nees is None:
            _, nees = pose_nees(log, estimate)
        if self.first is None:
            self.first = job_series(log, estimate, self.decimate_hz, nees)
        self.runs += estimate.runs
        error = estimate.parameters - _true_parameters_at(
            log, truth, estimate.update_t, estimate.runs
        )
        nees_stats = _finite_statistics(nees) if nees.size else None
        param_stats = _finite_statistics(error) if estimate.update_t.size else None
        self.nees = _merge_or_set(self.nees, nees_stats)
        self.params = _merge_or_set(self.params, param_stats)

    def result(self) -> dict[str, np.ndarray]:
        if self.first is None:
            raise ValueError("SeriesMerger.result before any chunk was added")
        series = dict(self.first)
        if self.runs == int(series["nees_runs"]):  # one chunk: job_series as it is
            return series
        series["nees_runs"] = np.array(float(self.runs))
        if self.nees is not None:
            series["nees_mean"] = np.asarray(self.nees[1], dtype=np.float64)
        if self.params is not None:
            count, mean, m2 = self.params
            series["param_mean"] = np.asarray(mean, dtype=np.float64)
            with np.errstate(invalid="ignore", divide="ignore"):
                series["param_std_runs"] = np.where(
                    count > 1, np.sqrt(m2 / np.maximum(count - 1, 1)), np.nan
                )
        return {key: np.asarray(series[key], dtype=np.float64) for key in SERIES_KEYS}


def _merge_or_set(
    current: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
    new: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    if new is None:
        return current
    return new if current is None else _merge_statistics(current, new)
