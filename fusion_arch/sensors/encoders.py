"""Wheel encoders of a differential-drive robot: mean rim speeds from tick counts.

True rim speeds (docs/architecture.md §3, ω = (v_R − v_L)/b, CCW positive; the paper writes the opposite sign):

    v_L = v_wheel − ω_wheel · b_true / 2,   v_R = v_wheel + ω_wheel · b_true / 2,
    b_true = (1 + s_track) · b_nominal,

with v_wheel, ω_wheel the body velocities the rims imply (``Truth.wheel_v``, ``wheel_omega``;
they differ from the ground velocities where the wheels slip). The raw (uncalibrated) rim distance
is the true one divided by (1 + s), the inverse of the correction ``v = (1 + s) · v_raw``
(s = s_left, s_right), so the raw cumulative distance at time t is

    D(t) = (∫ v_wheel dt ∓ ∫ ω_wheel dt · b_true / 2) / (1 + s),

exact for the zero-order-hold truth. A quadrature counter of tick length ℓ with a random initial
phase φ ∈ [0, 1) of a tick (per run and wheel) holds n(t) = ⌊D(t)/ℓ + φ⌋; sample k reports the
mean speed over its window (t_k − τ_lat − Δ_k, t_k − τ_lat],

    v_k = (n(t_k − τ_lat) − n(t_k − τ_lat − Δ_k)) · ℓ / Δ_k,

so the distance error is bounded by one tick per sample and never accumulates (Borenstein,
Everett & Feng, *Where am I?*, 1996, §1.1). ℓ = 0 gives the exact raw interval mean. Optional
white speed noise (std per sample) is added on top; with ``still_reads_zero`` it is not added to a
wheel that does not turn over the sample (a wheel controller's speed estimate of a motionless
wheel is exactly zero, as the odometry of a robot standing still is).

The count error is the difference of two count phases, so its per-sample variance is
(ℓ/Δ)² / 6 (two independent uniform phases, each (ℓ/Δ)²/12); that is what
:meth:`WheelEncoders.measurement_noise_std` reports, with the caveat that consecutive errors are
negatively correlated (their sum telescopes).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from fusion_arch.log import sample_intervals
from fusion_arch.sensors.base import (
    Draw,
    NoiseSpec,
    SensorModel,
    SimulationInput,
    check_nonnegative,
)
from fusion_arch.truth_sampling import cumulative, interval_mean


class WheelEncoders(SensorModel):
    """Left/right wheel encoders: raw mean rim speeds v_left, v_right [m/s] per interval.

    Args:
        rate_hz, latency_s, start_offset_s, jitter_s, dropout_probability, outage_windows_s:
            see :class:`~fusion_arch.sensors.base.SensorModel`.
        tick_length_m: rim distance per encoder count [m] (wheel circumference / counts per
            wheel revolution); 0 disables the quantization.
        speed_noise_std_m_per_s: white noise std added to each speed sample [m/s].
        still_reads_zero: no speed noise on samples over which the wheel does not turn.
        s_left, s_right, s_track: priors ``{mean, std}`` of the scale factor errors
            (dimensionless; paper S_L, S_R, S_D).
    """

    stream_name = "encoders"
    averaging = "interval"
    parameter_names = ("s_left", "s_right", "s_track")

    def __init__(
        self,
        rate_hz: float = 100.0,
        latency_s: float = 0.0,
        start_offset_s: float = 0.0,
        jitter_s: float = 0.0,
        dropout_probability: float = 0.0,
        outage_windows_s: Sequence[Sequence[float]] | None = None,
        tick_length_m: float = 0.0,
        speed_noise_std_m_per_s: float = 0.0,
        s_left: Mapping[str, Any] | None = None,
        s_right: Mapping[str, Any] | None = None,
        s_track: Mapping[str, Any] | None = None,
        still_reads_zero: bool = False,
    ) -> None:
        super().__init__(
            rate_hz,
            latency_s,
            start_offset_s,
            jitter_s,
            dropout_probability,
            outage_windows_s,
            priors={"s_left": s_left, "s_right": s_right, "s_track": s_track},
        )
        owner = type(self).__name__
        self.tick_length_m = check_nonnegative(owner, "tick_length_m", tick_length_m, "m")
        self.speed_noise_std_m_per_s = check_nonnegative(
            owner, "speed_noise_std_m_per_s", speed_noise_std_m_per_s, "m/s"
        )
        if not isinstance(still_reads_zero, bool):
            raise ValueError(
                f"{owner}: still_reads_zero must be true or false, got {still_reads_zero!r}"
            )
        self.still_reads_zero = still_reads_zero

    def measurement_noise_std(self, interval_s: float | None = None) -> np.ndarray:
        """(2,) per-sample speed noise std [m/s]: white noise and tick-count error (ℓ/Δ)/√6."""
        delta = self._interval(interval_s)
        quantization = self.tick_length_m / delta / np.sqrt(6.0)
        return np.full(2, np.hypot(self.speed_noise_std_m_per_s, quantization))

    def noise_spec(self) -> NoiseSpec:
        """Per-sample std with the tick error, white part ``speed_noise_std_m_per_s`` alone, and
        the count length ℓ = ``tick_length_m`` (tick errors telescope; see the module doc)."""
        return NoiseSpec(
            sample_period_s=self.sample_period_s,
            per_sample_std=self.measurement_noise_std(),
            white_std=np.full(2, self.speed_noise_std_m_per_s),
            bias_random_walk=np.zeros(2),
            count_length=self.tick_length_m,
        )

    def _extra_attrs(self) -> dict[str, Any]:
        return {
            "tick_length_m": self.tick_length_m,
            "speed_noise_std_m_per_s": self.speed_noise_std_m_per_s,
            # only when set: logs of the grades without it keep their header byte for byte
            **({"still_reads_zero": True} if self.still_reads_zero else {}),
        }

    def _true_quantities(self, inputs: SimulationInput, t: np.ndarray) -> dict[str, np.ndarray]:
        truth = inputs.truth
        start, end = self.measurement_windows(t)
        true = {
            "interval_s": sample_intervals(t, self.rate_hz),
            "wheel_v": interval_mean(truth, "wheel_v", start, end),
            "wheel_omega": interval_mean(truth, "wheel_omega", start, end),
        }
        if self.tick_length_m > 0:
            for name in ("wheel_v", "wheel_omega"):
                c = cumulative(truth, name)
                true[f"{name}_integral_start"] = np.interp(start, truth.t, c)
                true[f"{name}_integral_end"] = np.interp(end, truth.t, c)
        return true

    def _run_draws(self, n: int) -> list[Draw]:
        return [Draw("tick_phase", (2,), "uniform"), Draw("speed_noise", (n, 2))]

    def _readings(
        self,
        inputs: SimulationInput,
        t: np.ndarray,
        true: dict[str, np.ndarray],
        parameters: dict[str, np.ndarray],
        draws: dict[str, np.ndarray],
    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        half_track = 0.5 * (1.0 + parameters["s_track"][:, None]) * inputs.nominal_track_width_m
        scales = (1.0 + parameters["s_left"][:, None], 1.0 + parameters["s_right"][:, None])
        signs = (-1.0, 1.0)
        values = np.empty((half_track.shape[0], t.size, 2))
        for wheel in range(2):
            if self.tick_length_m > 0:
                phase = draws["tick_phase"][:, wheel]
                speed = self._counted_speed(true, half_track, signs[wheel], scales[wheel], phase)
            else:
                speed = np.multiply(half_track, signs[wheel] * true["wheel_omega"])
                speed += true["wheel_v"]
                speed /= scales[wheel]
            np.multiply(
                draws["speed_noise"][:, :, wheel],
                self.speed_noise_std_m_per_s,
                out=values[:, :, wheel],
            )
            values[:, :, wheel] += speed
            if self.still_reads_zero:
                np.copyto(values[:, :, wheel], 0.0, where=speed == 0.0)
        return values, {}

    def _counted_speed(
        self,
        true: dict[str, np.ndarray],
        half_track: np.ndarray,
        sign: float,
        scale: np.ndarray,
        phase: np.ndarray,
    ) -> np.ndarray:
        """(K, N) Δticks · ℓ / Δ for one wheel (``sign`` −1 left, +1 right)."""
        counts = []
        for edge in ("start", "end"):
            count = np.multiply(half_track, sign * true[f"wheel_omega_integral_{edge}"])
            count += true[f"wheel_v_integral_{edge}"]  # true rim distance; / (1 + s): raw
            count /= scale
            count /= self.tick_length_m
            count += phase[:, None]
            counts.append(np.floor(count, out=count))
        speed = counts[1]
        speed -= counts[0]
        speed *= self.tick_length_m
        speed /= true["interval_s"]
        return speed
