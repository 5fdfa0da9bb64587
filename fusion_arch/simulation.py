"""Simulate K Monte Carlo runs of a scenario with a sensor grade into one :class:`SensorLog`.

scenario → truth (common to all runs) → sensor models (per-run parameters, noise, dropouts on one
shared timetable) → SensorLog. Run r draws only from ``component_rng(seed, r, <sensor>)``, so a
K-run call and K single-run calls with ``runs=[r]`` give bit-identical samples. A grade with a
``reference`` sensor (simulated GPS) also yields the log's per-run reference track, in an external
frame (scored like a recorded log's GPS, SE(2)-aligned), with its total std as covariance.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fusion_arch.log import Reference, SensorLog, Truth
from fusion_arch.scenarios.base import Scenario
from fusion_arch.sensors.base import SensorSuite


def run_indices(runs: int | Sequence[int]) -> list[int]:
    """``K`` → [0, …, K−1]; a sequence of run indices is taken as given."""
    if isinstance(runs, int | np.integer):
        if runs < 1:
            raise ValueError(f"runs must be a positive number of Monte Carlo runs, got {runs}")
        return list(range(int(runs)))
    indices = [int(r) for r in runs]
    if not indices or min(indices) < 0:
        raise ValueError(
            f"run indices must be a non-empty list of non-negative integers, got {runs!r}"
        )
    return indices


def simulate(
    scenario: Scenario,
    sensors: SensorSuite,
    runs: int | Sequence[int] = 1,
    seed: int = 0,
    truth: Truth | None = None,
) -> SensorLog:
    """Generate truth once, then K runs of sensor readings; returns a log with truth attached.

    ``truth``: the scenario's truth if already generated (``scenario.generate_truth()``, common to
    every run), so that runs simulated in chunks share one truth; generated here when None.
    """
    indices = run_indices(runs)
    if truth is None:
        truth = scenario.generate_truth()
    streams, parameters, tracks = sensors.simulate(
        truth=truth,
        environment=scenario.magnetic_environment,
        nominal_track_width_m=scenario.nominal_track_width_m,
        seed=seed,
        run_indices=indices,
        outages=scenario.sensor_outages,
    )
    fixes = sensors.simulate_reference(truth, seed, indices)
    reference = None
    if fixes is not None:
        std = float(np.hypot(sensors.reference.noise_std_m, sensors.reference.bias_std_m))
        reference = Reference(
            t=fixes.t,
            position=fixes.values,
            position_covariance=np.broadcast_to(std**2 * np.eye(2), (fixes.t.size, 2, 2)).copy(),
            source=f"simulated {type(sensors.reference).__name__} ({sensors.name})",
            frame="external",
        )
    return SensorLog(
        streams=streams,
        reference=reference,
        initial_pose=np.asarray(scenario.initial_pose, dtype=np.float64),
        nominal_track_width_m=float(scenario.nominal_track_width_m),
        truth=truth.with_parameters(parameters, tracks),
        meta={
            "scenario": scenario.name,
            "sensors": sensors.name,
            "seed": int(seed),
            "run_indices": indices,
            "generator": "fusion_arch.simulation.simulate",
        },
    )
