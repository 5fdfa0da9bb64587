"""Position fixes (GNSS- or UWB-like): world-frame position at instants, with noise and outages.

Sample k reports the robot's position at t_k − τ_lat (an instantaneous sensor),

    z_k = p(t_k − τ_lat) + β_k + n_k,    n_k ~ N(0, σ² I₂),

with an optional slowly wandering bias β (first-order Gauss–Markov per axis, steady-state std
σ_β, correlation time T_β; :func:`~fusion_arch.sensors.base.bias_drift`), e.g. multipath or an
anchor-survey error. Rate, latency, jitter, dropouts and outage windows (no fix under a roof, in
a tunnel) come from :class:`~fusion_arch.sensors.base.SensorModel`. The stream ``position_fix``
has columns (x, y) [m], world frame; it registers itself with the SensorLog format on import.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from fusion_arch.log import register_stream
from fusion_arch.sensors.base import (
    Draw,
    NoiseSpec,
    SensorModel,
    SimulationInput,
    bias_drift,
    check_nonnegative,
    check_positive,
)
from fusion_arch.truth_sampling import pose_at

register_stream("position_fix", ("x", "y"), "m")


class PositionFixSensor(SensorModel):
    """World-frame position fixes [m].

    Args:
        rate_hz, latency_s, start_offset_s, jitter_s, dropout_probability, outage_windows_s:
            see :class:`~fusion_arch.sensors.base.SensorModel`.
        noise_std_m: white noise std per axis and fix [m].
        bias_std_m: steady-state std of the Gauss–Markov bias per axis [m] (0: none).
        bias_correlation_time_s: its correlation time T_β [s].
    """

    stream_name = "position_fix"
    averaging = "instant"

    def __init__(
        self,
        rate_hz: float = 1.0,
        latency_s: float = 0.0,
        start_offset_s: float = 0.0,
        jitter_s: float = 0.0,
        dropout_probability: float = 0.0,
        outage_windows_s: Sequence[Sequence[float]] | None = None,
        noise_std_m: float = 0.5,
        bias_std_m: float = 0.0,
        bias_correlation_time_s: float = 60.0,
    ) -> None:
        super().__init__(
            rate_hz, latency_s, start_offset_s, jitter_s, dropout_probability, outage_windows_s
        )
        owner = type(self).__name__
        self.noise_std_m = check_positive(owner, "noise_std_m", noise_std_m, "m")
        self.bias_std_m = check_nonnegative(owner, "bias_std_m", bias_std_m, "m")
        self.bias_correlation_time_s = check_positive(
            owner, "bias_correlation_time_s", bias_correlation_time_s, "s"
        )

    def measurement_noise_std(self, interval_s: float | None = None) -> np.ndarray:
        """(2,) white noise std per axis [m] (the bias is not white)."""
        return np.full(2, self.noise_std_m)

    def bias_random_walk_std_per_sqrt_s(self) -> np.ndarray:
        """(2,) driving intensity q = σ_β·√(2/T_β) of the Gauss–Markov bias [m/√s]."""
        return np.full(2, self.bias_std_m * np.sqrt(2.0 / self.bias_correlation_time_s))

    def noise_spec(self) -> NoiseSpec:
        spec = super().noise_spec()
        return NoiseSpec(
            sample_period_s=spec.sample_period_s,
            per_sample_std=np.full(2, np.hypot(self.noise_std_m, self.bias_std_m)),
            white_std=spec.white_std,
            bias_random_walk=spec.bias_random_walk,
            bias_correlation_time_s=self.bias_correlation_time_s,
        )

    def _extra_attrs(self) -> dict[str, Any]:
        return {
            "noise_std_m": self.noise_std_m,
            "bias_std_m": self.bias_std_m,
            "bias_correlation_time_s": self.bias_correlation_time_s,
        }

    def _true_quantities(self, inputs: SimulationInput, t: np.ndarray) -> dict[str, np.ndarray]:
        instants, _ = self.measurement_windows(t)
        return {"position": pose_at(inputs.truth, instants)[:, :2]}

    def _run_draws(self, n: int) -> list[Draw]:
        return [Draw("noise", (n, 2)), Draw("bias", (n, 2))]

    def _readings(
        self,
        inputs: SimulationInput,
        t: np.ndarray,
        true: dict[str, np.ndarray],
        parameters: dict[str, np.ndarray],
        draws: dict[str, np.ndarray],
    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        q = float(self.bias_random_walk_std_per_sqrt_s()[0])
        start = draws["bias"][:, :1] * self.bias_std_m  # β₀ from the steady state
        decay = np.exp(-(t - t[0]) / self.bias_correlation_time_s)[None, :, None]
        bias = bias_drift(t, draws["bias"], q, self.bias_correlation_time_s) + decay * start
        values = true["position"][None] + self.noise_std_m * draws["noise"] + bias
        return values, {}


class ReferenceFix(PositionFixSensor):
    """Position fixes that are the simulation's *reference*, not a sensor a scheme reads.

    A recorded log's GPS is often the only reference there is (issue 9's held-out log); a grade's
    ``reference`` entry (:class:`~fusion_arch.sensors.base.SensorSuite`) simulates that: the same
    model as :class:`PositionFixSensor`, drawn from its own random numbers (component
    ``reference``), delivered as the log's per-run :class:`~fusion_arch.log.Reference`.
    """

    rng_component = "reference"
