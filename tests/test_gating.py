"""Compass acceptance: the paper's field-strength test, inclination, minimum healthy time, errors."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hydra.utils import instantiate
from omegaconf import OmegaConf

from fusion_arch.gating import (
    CompassGate,
    GatingError,
    _apply_min_healthy,
    _repeated_while_turning,
)
from fusion_arch.simulation import simulate
from fusion_arch.truth_sampling import disturbance_at

CONF = Path(__file__).resolve().parents[1] / "conf"


@pytest.fixture(scope="module")
def corridor_log():
    scenario = instantiate(OmegaConf.load(CONF / "scenario" / "paper_corridor.yaml"))
    sensors = instantiate(OmegaConf.load(CONF / "sensors" / "mems_2012.yaml"))
    return simulate(scenario, sensors, runs=20, seed=3)


def test_no_gate_accepts_every_valid_reading(corridor_log) -> None:
    t, ok = CompassGate().magnetometer_decisions(corridor_log)
    np.testing.assert_array_equal(ok, corridor_log.streams["compass"].valid)
    assert t.shape == corridor_log.streams["compass"].t.shape


def test_field_strength_gate_rejects_most_disturbed_readings(corridor_log) -> None:
    gate = instantiate(OmegaConf.load(CONF / "gating" / "field_strength.yaml"))
    t, ok = gate.magnetometer_decisions(corridor_log)
    disturbed = np.broadcast_to(disturbance_at(corridor_log.truth, t), ok.shape)
    rejected_disturbed = np.mean(~ok[disturbed])
    accepted_clean = np.mean(ok[~disturbed])
    # the corridor's middle radiator changes |B| with little heading error, so clean readings are
    # rejected too: recall on clean readings is well below 1, rejection of disturbed ones high.
    assert rejected_disturbed > 0.9, rejected_disturbed
    assert 0.3 < accepted_clean < 1.0, accepted_clean


def test_inclination_and_combined_are_stricter(corridor_log) -> None:
    field = CompassGate(name="f", field_strength_tolerance=0.05).magnetometer_decisions(
        corridor_log
    )[1]
    both = CompassGate(name="c", field_strength_tolerance=0.05, inclination_tolerance_deg=2.0)
    combined = both.magnetometer_decisions(corridor_log)[1]
    assert np.all(combined <= field) and combined.sum() < field.sum()


def test_min_healthy_time_delays_reacceptance() -> None:
    t = np.arange(10) * 0.5
    healthy = np.array([[1, 1, 0, 1, 1, 1, 1, 0, 1, 1]], dtype=bool)
    np.testing.assert_array_equal(_apply_min_healthy(t, healthy, 0.0), healthy)
    expected = np.array([[1, 1, 0, 0, 0, 1, 1, 0, 0, 0]], dtype=bool)
    np.testing.assert_array_equal(_apply_min_healthy(t, healthy, 1.0), expected)


def _min_healthy_loop(t: np.ndarray, healthy: np.ndarray, min_healthy_s: float) -> np.ndarray:
    """The streak rule written as the sample-by-sample scan it states."""
    accepted = np.zeros_like(healthy)
    since = np.full(healthy.shape[0], -np.inf)  # healthy since the start: accept at once
    for c in range(t.size):
        h = healthy[:, c]
        since = np.where(~h, np.inf, np.where(np.isposinf(since), t[c], since))
        accepted[:, c] = h & (t[c] - since >= min_healthy_s)
    return accepted


def test_min_healthy_time_equals_the_sample_scan_on_random_streaks() -> None:
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.05, 0.15, 400))
    healthy = rng.uniform(size=(7, 400)) < 0.93
    healthy[0] = True  # healthy from the start: accepted at once
    healthy[1, :50] = False
    for seconds in (0.3, 1.0, 4.0):
        want = _min_healthy_loop(t, healthy, seconds)
        np.testing.assert_array_equal(_apply_min_healthy(t, healthy, seconds), want)
        assert 0 < want[2:].sum() < healthy[2:].sum()


def test_stuck_compass_scan_compiled_equals_the_numpy_loop() -> None:
    """Compass values held while the field turns (stuck), NaN gaps in both streams, field
    headings across ±π (the unwrapping): the compiled scan flags exactly the same samples."""
    rng = np.random.default_rng(8)
    runs, samples = 5, 600
    field = np.cumsum(rng.normal(0.0, 0.05, (runs, samples)), axis=1) + 3.0
    field = np.angle(np.exp(1j * field))
    heading = field + rng.normal(0.0, 0.01, (runs, samples))
    for k in range(runs):
        for start in rng.integers(0, samples - 60, 4):
            heading[k, start : start + rng.integers(5, 60)] = heading[k, start]  # stuck
    heading[rng.uniform(size=heading.shape) < 0.03] = np.nan
    field[rng.uniform(size=field.shape) < 0.03] = np.nan
    field[2, :10] = np.nan  # no field at the start
    tolerance = np.radians(2.0)
    want = _repeated_while_turning(heading, field, tolerance, compiled=False)
    np.testing.assert_array_equal(_repeated_while_turning(heading, field, tolerance), want)
    assert 0 < want.sum() < want.size


def test_magnetometer_gate_without_magnetometer_is_a_clear_error(corridor_log) -> None:
    log = replace(
        corridor_log, streams={k: v for k, v in corridor_log.streams.items() if k != "magnetometer"}
    )
    with pytest.raises(GatingError, match="needs a magnetometer stream and this log has none"):
        CompassGate(name="field_strength", field_strength_tolerance=0.05).magnetometer_decisions(
            log
        )


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"field_strength_tolerance": -1}, "field_strength_tolerance"),
        ({"chi2_probability": 1.5}, "chi2_probability"),
        ({"min_healthy_s": -1}, "min_healthy_s"),
    ],
)
def test_bad_gate_arguments(kwargs, message) -> None:
    with pytest.raises(ValueError, match=message):
        CompassGate(**kwargs)
