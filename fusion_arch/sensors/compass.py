"""Electronic compass: heading from the disturbed horizontal magnetic field at an instant.

    ψ_k = heading_from_body_field(B_body(pose(t_k − τ_lat)))      (disturbed heading),
    ψ_raw,k = Q(wrap(ψ_k − b_compass + n_k)),    n_k ~ N(0, σ²),

the inverse of the correction θ = ψ_raw + b_compass (docs/architecture.md §3; paper B_c), with the heading an
ideal compass derives from the body-frame field (α − atan2(B_y, B_x), see
:mod:`fusion_arch.scenarios.magnetic`), so ferromagnetic disturbances shift it exactly as they
turn the horizontal field. Q rounds to the output resolution (a divisor of 360°) and the result is
wrapped to (−π, π]. Noise and resolution are configured in degrees, as datasheets state them; the
reading and the b_compass prior are in radians.

**Heading from an AHRS** (``ahrs_time_constant_s`` = τ > 0): many robots have no compass module
but an IMU whose orientation comes from a magnetometer-aided attitude filter (a complementary
filter, Mahony et al. 2008, IEEE TAC 53(5)); its yaw follows the gyro at short time scales and the
magnetic heading at long ones. With the gyro taken as exact, its error is the magnetic deflection
δ(t) = wrap(ψ_mag(t) − θ(t)) low-passed with time constant τ,

    τ·dδ̄/dt = δ − δ̄,  δ̄(t₀) = δ(t₀),     ψ_k = θ(t_k − τ_lat) + δ̄(t_k − τ_lat),

integrated exactly per step of the truth grid (δ held over each step). A slow pass beside a row of
parked cars thus deflects the heading smoothly for as long as the cars are near — the coloured
disturbance of issue 9's held-out log (up to 40° for minutes), which no white-noise innovation
gate can reject.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.log import Truth
from fusion_arch.scenarios.magnetic import MagneticEnvironment
from fusion_arch.sensors.base import Draw, SensorModel, SimulationInput, check_nonnegative, quantize
from fusion_arch.truth_sampling import pose_at


class ElectronicCompass(SensorModel):
    """Heading [rad] CCW from world x, wrapped to (−π, π], sampled at instants.

    Args:
        rate_hz, latency_s, start_offset_s, jitter_s, dropout_probability, outage_windows_s:
            see :class:`~fusion_arch.sensors.base.SensorModel`.
        noise_std_deg: white heading noise std per sample [°].
        resolution_deg: output step [°], 0 (off) or a divisor of 360°.
        b_compass: prior ``{mean, std}`` of the heading bias [rad] (paper B_c).
        ahrs_time_constant_s: τ [s] of an AHRS's magnetic correction (module docstring); 0: an
            electronic compass reading the field at the instant.
    """

    stream_name = "compass"
    averaging = "instant"
    parameter_names = ("b_compass",)

    def __init__(
        self,
        rate_hz: float = 10.0,
        latency_s: float = 0.0,
        start_offset_s: float = 0.0,
        jitter_s: float = 0.0,
        dropout_probability: float = 0.0,
        outage_windows_s: Sequence[Sequence[float]] | None = None,
        noise_std_deg: float = 0.0,
        resolution_deg: float = 0.0,
        b_compass: Mapping[str, Any] | None = None,
        ahrs_time_constant_s: float = 0.0,
    ) -> None:
        super().__init__(
            rate_hz,
            latency_s,
            start_offset_s,
            jitter_s,
            dropout_probability,
            outage_windows_s,
            priors={"b_compass": b_compass},
        )
        owner = type(self).__name__
        self.noise_std_deg = check_nonnegative(owner, "noise_std_deg", noise_std_deg, "degrees")
        self.resolution_deg = check_nonnegative(owner, "resolution_deg", resolution_deg, "degrees")
        self.ahrs_time_constant_s = check_nonnegative(
            owner, "ahrs_time_constant_s", ahrs_time_constant_s, "s"
        )
        if self.resolution_deg > 0:
            steps = 360.0 / self.resolution_deg
            if abs(steps - round(steps)) > 1e-9 * steps:
                raise ValueError(
                    f"{owner}: resolution_deg must divide 360° (e.g. 1, 0.5, 0.1), "
                    f"got {resolution_deg!r}"
                )

    @property
    def noise_std_rad(self) -> float:
        return float(np.radians(self.noise_std_deg))

    @property
    def resolution_rad(self) -> float:
        return float(np.radians(self.resolution_deg))

    def measurement_noise_std(self, interval_s: float | None = None) -> np.ndarray:
        """(1,) per-sample std [rad]: √(σ² + step²/12)."""
        return np.array([np.sqrt(self.noise_std_rad**2 + self.resolution_rad**2 / 12.0)])

    def _extra_attrs(self) -> dict[str, Any]:
        return {
            "noise_std_deg": self.noise_std_deg,
            "resolution_deg": self.resolution_deg,
            "resolution_rad": self.resolution_rad,
            # only when set: logs of instantaneous compasses keep their header byte for byte
            **(
                {"ahrs_time_constant_s": self.ahrs_time_constant_s}
                if self.ahrs_time_constant_s > 0
                else {}
            ),
        }

    def _true_quantities(self, inputs: SimulationInput, t: np.ndarray) -> dict[str, np.ndarray]:
        environment = inputs.environment
        if environment is None:
            raise ValueError("ElectronicCompass: needs a MagneticEnvironment, got None")
        _, instant = self.measurement_windows(t)
        if self.ahrs_time_constant_s > 0:
            return {"heading": self._ahrs_heading(inputs, instant)}
        field = environment.field_body(pose_at(inputs.truth, instant)).reshape(-1, 3)
        return {"heading": environment.heading_from_body_field(field)}

    def _ahrs_heading(self, inputs: SimulationInput, instant: np.ndarray) -> np.ndarray:
        """θ + δ̄ at ``instant`` (module docstring), δ̄ low-passed on the truth grid."""
        truth = inputs.truth
        heading = _AHRS_GRID.get(truth, inputs.environment, self.ahrs_time_constant_s)
        return wrap_angle(np.interp(instant, truth.t, heading))

    def _run_draws(self, n: int) -> list[Draw]:
        return [Draw("noise", (n,))]

    def _readings(
        self,
        inputs: SimulationInput,
        t: np.ndarray,
        true: dict[str, np.ndarray],
        parameters: dict[str, np.ndarray],
        draws: dict[str, np.ndarray],
    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        heading = (
            true["heading"] - parameters["b_compass"][:, None] + self.noise_std_rad * draws["noise"]
        )
        values = wrap_angle(quantize(wrap_angle(heading), self.resolution_rad))
        return values[:, :, None], {}


def _ahrs_grid_heading(
    truth: Truth, environment: MagneticEnvironment, time_constant_s: float
) -> np.ndarray:
    """unwrap(θ) + δ̄ on the truth grid: the deflection δ = wrap(ψ_magnetic − θ) of the truth
    poses, low-passed by the AHRS's first-order filter of ``time_constant_s``."""
    pose = truth.pose
    magnetic = environment.heading_from_body_field(environment.field_body(pose).reshape(-1, 3))
    deflection = wrap_angle(magnetic - pose[:, 2])
    decay = np.exp(-np.diff(truth.t) / time_constant_s)
    low_passed = np.empty_like(deflection)
    low_passed[0] = deflection[0]
    # δ̄[k+1] = a·δ̄[k] + (1 − a)·δ[k]: a first-order recursion (scipy.signal.lfilter needs a
    # constant step; the truth grid's steps are equal only up to rounding)
    if np.allclose(decay, decay[0], rtol=0, atol=1e-12):
        from scipy.signal import lfilter

        a = float(decay[0])
        low_passed[1:], _ = lfilter([1.0 - a], [1.0, -a], deflection[:-1], zi=[a * deflection[0]])
    else:
        for k, a in enumerate(decay):
            low_passed[k + 1] = a * low_passed[k] + (1.0 - a) * deflection[k]
    return np.unwrap(pose[:, 2]) + low_passed


class _LastTruthGrid:
    """:func:`_ahrs_grid_heading` of the last truth it was asked for, kept: it depends on the
    truth, the environment and the time constant only, never on a run, and a job simulates its
    runs chunk by chunk on one :class:`~fusion_arch.log.Truth` (``fusion_arch.pipeline``) — a
    held-out-like job of one-run chunks computed it 20 times, ≈ 90 % of each run's sensor
    simulation. The entry holds the truth itself, so the identity it is matched by cannot pass
    to another object while it is kept; one entry, so memory is one truth-grid array."""

    def __init__(self) -> None:
        self._key: tuple[Truth, MagneticEnvironment, float] | None = None
        self._value: np.ndarray | None = None

    def get(self, truth: Truth, environment: MagneticEnvironment, time_constant_s: float):
        key = self._key
        if (
            key is None
            or key[0] is not truth
            or key[1] != environment
            or key[2] != time_constant_s
            or self._value is None
        ):
            self._key, self._value = None, None
            value = _ahrs_grid_heading(truth, environment, time_constant_s)
            value.flags.writeable = False
            self._key, self._value = (truth, environment, time_constant_s), value
        return self._value


_AHRS_GRID = _LastTruthGrid()
