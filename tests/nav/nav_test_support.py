"""Synthetic analytic motions and exact sensor logs for the nav tests.

A motion has constant yaw rate ω and speed v(t) = v0 + a·t (a ≠ 0 only on straight lines), so
interval means, pose and velocity have closed forms. Raw readings invert the correction form
``corrected = (1 + s)·raw + b`` with the chosen true parameters, without noise, on jittered
timetables with latency: sample k of an interval sensor is the exact mean over
(t_{k−1} − latency, t_k − latency] (docs/architecture.md §3, SensorLog docstring).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.log import SensorLog, Stream, sample_intervals
from fusion_arch.nav import parameters as P
from fusion_arch.nav.error_model import ErrorStateNoise
from fusion_arch.nav.preintegration import NavInputs

TRACK_NOMINAL = 0.32


@dataclass(frozen=True)
class Motion:
    """Planar motion from pose0 at t = 0 with constant ω and speed v0 + a·t."""

    v0: float
    omega: float
    accel: float = 0.0
    pose0: tuple[float, float, float] = (0.4, -0.3, 0.7)

    def __post_init__(self) -> None:
        if self.accel != 0.0 and self.omega != 0.0:
            raise ValueError("constant acceleration only on straight lines")

    def heading(self, t: np.ndarray) -> np.ndarray:
        return self.pose0[2] + self.omega * np.asarray(t)

    def speed(self, t: np.ndarray) -> np.ndarray:
        return self.v0 + self.accel * np.asarray(t)

    def position(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=np.float64)
        x0, y0, th0 = self.pose0
        if self.omega == 0.0:
            d = self.v0 * t + 0.5 * self.accel * t * t
            return np.stack([x0 + d * np.cos(th0), y0 + d * np.sin(th0)], axis=-1)
        r = self.v0 / self.omega
        th = self.heading(t)
        return np.stack(
            [x0 + r * (np.sin(th) - np.sin(th0)), y0 - r * (np.cos(th) - np.cos(th0))], axis=-1
        )

    def nav_state(self, t: float) -> np.ndarray:
        """(5,) true navigation state (x, y, θ, v_x, v_y) at t."""
        th = float(self.heading(t))
        v = float(self.speed(t))
        p = self.position(np.array(t))
        return np.array([p[0], p[1], float(wrap_angle(th)), v * np.cos(th), v * np.sin(th)])

    def mean_speed(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return self.v0 + self.accel * 0.5 * (np.asarray(a) + np.asarray(b))


def timetable(
    rate: float, duration: float, jitter: float, seed: int, t0: float = 0.0
) -> np.ndarray:
    """Stamps at ``rate`` over [t0, t0 + duration] with uniform jitter ± jitter/rate."""
    rng = np.random.default_rng(seed)
    n = int(np.floor(duration * rate)) + 1
    t = t0 + np.arange(n) / rate + rng.uniform(-jitter, jitter, n) / rate
    return np.sort(t)


def _intervals(t: np.ndarray, rate: float, latency: float) -> tuple[np.ndarray, np.ndarray]:
    end = t - latency
    return end - sample_intervals(t, rate), end


def exact_log(
    motion: Motion,
    parameters: np.ndarray,
    duration: float = 2.0,
    rates: dict[str, float] | None = None,
    latencies: dict[str, float] | None = None,
    jitter: float = 0.15,
    seed: int = 1,
    start: float = 0.2,
) -> SensorLog:
    """Noise-free log of ``motion`` for K = len(parameters) runs with those true parameters."""
    rates = {
        "encoders": 50.0,
        "gyro": 137.0,
        "accelerometer": 91.0,
        "compass": 20.0,
        **(rates or {}),
    }
    latencies = {
        "encoders": 0.004,
        "gyro": 0.0023,
        "accelerometer": 0.0061,
        "compass": 0.013,
        **(latencies or {}),
    }
    p = np.asarray(parameters, dtype=np.float64)
    k = p.shape[0]
    b_true = (1.0 + p[:, P.S_TRACK]) * TRACK_NOMINAL
    streams = {}
    for i, name in enumerate(("encoders", "gyro", "accelerometer", "compass")):
        # the inertial and compass streams span the encoder grid with a margin at both ends
        margin = 0.0 if name == "encoders" else 0.05
        t = timetable(rates[name], duration + 2 * margin, jitter, seed + i, t0=start - margin)
        attrs = {"rate_hz": rates[name], "latency_s": latencies[name], "averaging": "interval"}
        a, b = _intervals(t, rates[name], latencies[name])
        if name == "encoders":
            v = motion.mean_speed(a, b)
            left = (v[None] - motion.omega * b_true[:, None] / 2) / (1 + p[:, P.S_LEFT, None])
            right = (v[None] + motion.omega * b_true[:, None] / 2) / (1 + p[:, P.S_RIGHT, None])
            values = np.stack([left, right], axis=-1)
        elif name == "gyro":
            rate = (motion.omega - p[:, P.B_GYRO]) / (1 + p[:, P.S_GYRO])
            values = np.broadcast_to(rate[:, None, None], (k, t.size, 1)).copy()
        elif name == "accelerometer":
            ay = motion.omega * motion.mean_speed(a, b)
            raw_x = (motion.accel - p[:, P.B_ACC_X, None]) / (1 + p[:, P.S_ACC_X, None])
            raw_x = np.broadcast_to(raw_x, (k, t.size))
            raw_y = (ay[None] - p[:, P.B_ACC_Y, None]) / (1 + p[:, P.S_ACC_Y, None])
            values = np.stack([raw_x, raw_y], axis=-1)
        else:
            attrs["averaging"] = "instant"
            heading = motion.heading(t - latencies[name])
            values = wrap_angle(heading[None] - p[:, P.B_COMPASS, None])[..., None]
        streams[name] = Stream(t=t, values=np.ascontiguousarray(values), attrs=attrs)
    return SensorLog(
        streams=streams, initial_pose=np.array(motion.pose0), nominal_track_width_m=TRACK_NOMINAL
    )


def random_parameters(runs: int, seed: int = 0, scale: float = 1.0) -> np.ndarray:
    """(K, 10) plausible non-trivial parameters."""
    rng = np.random.default_rng(seed)
    spread = np.array([0.03, 0.03, 0.05, 0.04, 0.02, 0.05, 0.1, 0.05, 0.1, 0.05])
    return scale * spread * rng.uniform(-1, 1, (runs, P.N_PARAMETERS))


def random_inputs(
    runs: int, steps: int, seed: int = 0, modes: bool = True, dt: float = 0.01
) -> NavInputs:
    """NavInputs with random turning readings; with ``modes`` some runs have dropouts."""
    rng = np.random.default_rng(seed)
    step_dt = dt * rng.uniform(0.8, 1.2, steps)
    time = 1.0 + np.cumsum(step_dt)
    left = 0.5 + 0.25 * rng.uniform(-1, 1, (runs, steps))
    right = 0.5 + 0.25 * rng.uniform(-1, 1, (runs, steps))
    gyro = ((right - left) / TRACK_NOMINAL + 0.05 * rng.standard_normal((runs, steps))) * step_dt
    ax = rng.uniform(-0.5, 0.5, (runs, steps)) * step_dt
    ay = rng.uniform(-0.8, 0.8, (runs, steps)) * step_dt
    enc_ok = np.ones((runs, steps), dtype=bool)
    gyr_ok = np.ones((runs, steps), dtype=bool)
    acc_ok = np.ones((runs, steps), dtype=bool)
    if modes:
        for r in range(1, runs):
            enc_ok[r] = rng.uniform(size=steps) > 0.3
            gyr_ok[r] = rng.uniform(size=steps) > 0.3
            acc_ok[r] = rng.uniform(size=steps) > 0.3
    return NavInputs(
        time=time,
        dt=step_dt,
        encoder_left=np.where(enc_ok, left, 0.0),
        encoder_right=np.where(enc_ok, right, 0.0),
        gyro_integral=np.where(gyr_ok, gyro, 0.0),
        accel_x_integral=np.where(acc_ok, ax, 0.0),
        accel_y_integral=np.where(acc_ok, ay, 0.0),
        encoder_available=enc_ok,
        gyro_available=gyr_ok,
        accel_available=acc_ok,
        nominal_track_width_m=TRACK_NOMINAL,
    )


def random_states(runs: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    s = np.empty((runs, 5))
    s[:, :2] = rng.uniform(-1, 1, (runs, 2))
    s[:, 2] = rng.uniform(-2.5, 2.5, runs)
    s[:, 3:] = rng.uniform(-0.5, 0.5, (runs, 2))
    return s


def central_difference(func, x: np.ndarray, step: float | np.ndarray = 1e-3) -> np.ndarray:
    """(K, m, n) Jacobian of func: (K, n) -> (K, m) by the fourth-order central difference
    (8·[f(x+h) − f(x−h)] − [f(x+2h) − f(x−2h)]) / 12h: truncation O(h⁴) lets h be large enough
    that rounding stays far below the 1e-6 relative tolerance even for entries of order 1e-8."""
    x = np.asarray(x, dtype=np.float64)
    steps = np.broadcast_to(np.asarray(step, dtype=np.float64), (x.shape[1],))
    cols = []
    for i in range(x.shape[1]):
        e = np.zeros_like(x)
        e[:, i] = steps[i]
        f = lambda y: np.asarray(func(y), dtype=np.float64)  # noqa: E731
        cols.append((8 * (f(x + e) - f(x - e)) - (f(x + 2 * e) - f(x - 2 * e))) / (12 * steps[i]))
    return np.stack(cols, axis=-1)


def assert_jacobian(analytic: np.ndarray, numeric: np.ndarray, rtol: float = 1e-6) -> None:
    """Every entry equal to relative ``rtol``; atol 1e-12 only absorbs rounding on exact zeros."""
    np.testing.assert_allclose(analytic, numeric, rtol=rtol, atol=1e-12)


#: Error-state noise of the block-model tests: white sensor noise and a few parameter walks.
NOISE = ErrorStateNoise.from_random_walks(
    encoder_speed_std=0.01,
    gyro_noise_density=0.003,
    accel_noise_density=0.02,
    b_gyro=1e-4,
    b_acc_x=1e-3,
    b_acc_y=1e-3,
    s_left=1e-5,
    b_compass=1e-4,
)


def assert_every_fallback(increments) -> None:
    """The block's steps use every heading source (gyro, encoders, held), both speed sources
    (encoders, INS) and every INS source (accelerometer, slaved, held): a dropout test reaches
    every navigation mode."""
    assert {0, 1, 2} <= set(np.unique(increments.heading_source))
    assert {0, 1} <= set(np.unique(increments.speed_source))
    assert {0, 1, 2} <= set(np.unique(increments.ins_source))


def assert_rows_equal(got, want, tolerance: float = 1e-13) -> None:
    """Two MeasurementRows are the same rows: validity, names and samples exactly, innovation,
    Jacobian and variance to ``tolerance`` (relative, and absolute against the largest entry)."""
    np.testing.assert_array_equal(got.valid, want.valid)
    assert got.names == want.names
    np.testing.assert_array_equal(got.sample, want.sample)
    for field in ("innovation", "jacobian", "variance"):
        a, b = np.asarray(getattr(got, field)), np.asarray(getattr(want, field))
        assert a.shape == b.shape, field
        np.testing.assert_allclose(
            a, b, rtol=tolerance, atol=tolerance * np.abs(b).max(), err_msg=field
        )
