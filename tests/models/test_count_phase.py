"""The count-phase model (fusion_arch/models/count_phase.py) against the simulated encoder's own
counting (``WheelEncoders._counted_speed``, n = ⌊D/ℓ + φ⌋): the raw distance error of every
sample is exactly −(ε_e − ε_s) of the centred phases, a standing wheel keeps its phase, and the
phases are uniform over a tick (variance ℓ²/12) so that errors telescope — their sum over a whole
run has the variance of two phases, ℓ²/6, however many samples it spans."""

from __future__ import annotations

import numpy as np

from fusion_arch.models.count_phase import phase_variance
from fusion_arch.sensors.encoders import WheelEncoders

TICK_M = 2e-3
RUNS, SAMPLES, INTERVAL_S = 4000, 50, 0.01


def _counted(distance_start: np.ndarray, distance_end: np.ndarray, phase: np.ndarray):
    """Raw distance per sample [m] counted by the simulator for a right wheel of scale 1 on a
    robot without turning (rim distance = the path's)."""
    encoders = WheelEncoders(rate_hz=1.0 / INTERVAL_S, tick_length_m=TICK_M)
    zeros = np.zeros_like(distance_start)
    true = {
        "wheel_omega_integral_start": zeros,
        "wheel_omega_integral_end": zeros,
        "wheel_v_integral_start": distance_start,
        "wheel_v_integral_end": distance_end,
        "interval_s": np.full(distance_start.shape[1], INTERVAL_S),
    }
    ones = np.ones((distance_start.shape[0], 1))
    speed = encoders._counted_speed(true, 0.5 * ones, 1.0, ones, phase)
    return speed * INTERVAL_S


def _centred_phase(distance: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """ε = frac(D/ℓ + φ)·ℓ − ℓ/2: the distance not shown yet, centred."""
    return np.mod(distance / TICK_M + phase[:, None], 1.0) * TICK_M - 0.5 * TICK_M


def _paths(rng: np.random.Generator) -> np.ndarray:
    """(K, N + 1) rim distances at the sample edges: random speeds, some samples standing."""
    speed = rng.uniform(0.05, 0.6, (RUNS, SAMPLES))
    speed[:, 10:15] = 0.0  # standing
    return np.concatenate([np.zeros((RUNS, 1)), np.cumsum(speed * INTERVAL_S, axis=1)], axis=1)


def test_sample_error_is_the_phase_difference_and_a_standing_wheel_keeps_its_phase() -> None:
    rng = np.random.default_rng(12)
    distance = _paths(rng)
    phase = rng.uniform(size=RUNS)
    measured = _counted(distance[:, :-1], distance[:, 1:], phase)
    error = measured - np.diff(distance, axis=1)
    eps = _centred_phase(distance, phase)
    np.testing.assert_allclose(error, -(eps[:, 1:] - eps[:, :-1]), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(measured[:, 10:15], 0.0)  # standing: no count
    np.testing.assert_allclose(eps[:, 11:16], eps[:, 10:11].repeat(5, axis=1), atol=1e-15)


def test_phases_are_uniform_over_a_tick_and_the_errors_telescope() -> None:
    rng = np.random.default_rng(13)
    distance = _paths(rng)
    phase = rng.uniform(size=RUNS)
    error = _counted(distance[:, :-1], distance[:, 1:], phase) - np.diff(distance, axis=1)
    eps = _centred_phase(distance, phase)
    # K = 4000 draws: a sample variance of a uniform is within ±3 % (≈ 3 σ) of its value
    np.testing.assert_allclose(np.var(eps[:, -1]), phase_variance(TICK_M), rtol=0.03)
    one_sample = np.var(error[:, 0])
    np.testing.assert_allclose(one_sample, 2 * phase_variance(TICK_M), rtol=0.05)
    whole_run = np.var(error.sum(axis=1))  # 50 samples, yet two phases' worth
    np.testing.assert_allclose(whole_run, 2 * phase_variance(TICK_M), rtol=0.05)
    # white errors would add up to 50 times that: the correlation the model carries
    assert whole_run < 0.1 * SAMPLES * one_sample
