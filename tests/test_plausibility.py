"""Sensor plausibility, fault injection and the stuck-compass test of the gate."""

from __future__ import annotations

from dataclasses import replace
from functools import cache

import numpy as np
import pytest
from hydra import compose, initialize_config_module
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from fusion_arch.errors import ConfigError
from fusion_arch.experiment import instantiate_dataset, run
from fusion_arch.faults import Fault, FaultInjection
from fusion_arch.log import SensorLog, Stream
from fusion_arch.paths import CONFIG_MODULE, config_dir
from fusion_arch.plausibility import PlausibilityCheck, StreamLimits, implausible
from fusion_arch.simulation import simulate


@cache
def _composed(group: str, name: str) -> DictConfig:
    """The option as Hydra composes it (a sensor grade may build on another's defaults list)."""
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        return compose(config_name="config", overrides=[f"{group}={name}"])[group]


def _load(group: str, name: str):
    return instantiate(_composed(group, name), _convert_="all")


def _options(group: str) -> list[str]:
    return sorted(p.stem for p in (config_dir() / group).glob("*.yaml"))


def _stream(values: list[float], rate: float = 100.0, noise: float | None = 0.01) -> Stream:
    t = np.arange(len(values)) / rate
    attrs = {"rate_hz": rate} | ({} if noise is None else {"measurement_noise_std": [noise]})
    return Stream(t=t, values=np.asarray(values, dtype=float)[None, :, None], attrs=attrs)


def test_a_spike_of_several_samples_removes_exactly_those_samples() -> None:
    values = [0.0] * 10 + [3.0] * 5 + [0.01, -0.01, 0.0] + [0.0] * 5
    limits = StreamLimits(min=-5.2, max=5.2, max_rate_per_s=10.0, step_margin=0.6)
    reject = implausible(_stream(values), limits)
    assert np.flatnonzero(reject[0]).tolist() == [10, 11, 12, 13, 14]


def test_range_and_stuck_checks() -> None:
    limits = StreamLimits(min=-1.0, max=1.0, stuck_s=0.05)
    values = [0.1, 0.2, 7.0, 0.3] + [0.4] * 10 + [0.5]
    reject = implausible(_stream(values), limits)[0]
    assert reject[2]  # out of range
    # 0.4 first at index 4 (t = 0.04 s); repeated beyond 0.05 s from index 10 on
    assert np.flatnonzero(reject).tolist() == [2, 10, 11, 12, 13]
    # a noise-free stream (ideal grade) may repeat: no stuck check
    assert np.flatnonzero(implausible(_stream(values, noise=0.0), limits)[0]).tolist() == [2]
    assert np.flatnonzero(implausible(_stream(values, noise=None), limits)[0]).tolist() == [2]


def test_compass_differences_are_wrapped() -> None:
    heading = [3.1, -3.13, 3.12, -3.1, 1.0, -3.1]  # crossing ±π is no jump; 1.0 is
    limits = StreamLimits(max_rate_per_s=2.0, step_margin=0.35)
    assert np.flatnonzero(
        implausible(_stream(heading, 10.0), limits, wrapped=True)[0]
    ).tolist() == [4]


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"lidar": {"max": 1}}, "plausibility.limits.lidar: unknown stream"),
        ({"gyro": {"min": 2, "max": 1}}, "min must be below max"),
        ({"gyro": {"maximum": 1}}, "unknown key(s) maximum"),
        ({"gyro": {"stuck_s": -1}}, "stuck_s must be positive or null"),
        ({"gyro": {"max": "a lot"}}, "max must be a finite number or null"),
    ],
)
def test_plausibility_config_errors_name_the_key(spec: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        PlausibilityCheck("bad", spec)


def _corridor(runs: int = 2) -> SensorLog:
    return simulate(
        _load("scenario", "paper_corridor"), _load("sensors", "mems_2012"), runs, seed=5
    )


def test_faults_stuck_spike_and_value() -> None:
    log = _corridor()
    stuck = Fault("gyro", "stuck", start_s=10.0, duration_s=1.0).apply(
        log.streams["gyro"], log.start_time
    )
    gyro = log.streams["gyro"]
    window = np.flatnonzero((gyro.t >= log.start_time + 10) & (gyro.t <= log.start_time + 11))
    before = gyro.values[:, window[0] - 1]
    lost = ~np.isfinite(gyro.values[:, window, 0])
    held = np.where(lost, np.nan, before)
    np.testing.assert_array_equal(stuck.values[:, window, 0], held)
    np.testing.assert_array_equal(
        np.delete(stuck.values, window, 1), np.delete(gyro.values, window, 1)
    )
    spike = Fault("encoders", "spike", 12.0, 0.0, magnitude=1e6).apply(
        log.streams["encoders"], log.start_time
    )
    original = log.streams["encoders"].values
    same = (spike.values == original) | (np.isnan(spike.values) & np.isnan(original))
    changed = np.flatnonzero(~np.all(same, axis=(0, 2)))
    assert changed.size == 1  # a window shorter than a period: the one nearest sample
    compass = Fault("compass", "spike", 2.0, 0.3, magnitude=3.0).apply(
        log.streams["compass"], log.start_time
    )
    assert np.nanmax(np.abs(compass.values)) <= np.pi
    hung = Fault("compass", "stuck", 2.0, 0.5, value=1.2).apply(
        log.streams["compass"], log.start_time
    )
    inside = (hung.t >= log.start_time + 2) & (hung.t <= log.start_time + 2.5)
    assert set(np.unique(hung.values[:, inside][np.isfinite(hung.values[:, inside])])) == {1.2}


@pytest.mark.parametrize(
    ("event", "message"),
    [
        ({"stream": "lidar", "kind": "stuck", "start_s": 1}, "is not a stream"),
        ({"stream": "gyro", "kind": "melt", "start_s": 1}, "kind='melt'; allowed: stuck, spike"),
        ({"stream": "gyro", "kind": "spike", "start_s": 1}, "a spike needs a non-zero magnitude"),
        (
            {"stream": "gyro", "kind": "stuck", "start_s": -1},
            "start_s must be a finite number >= 0",
        ),
        (
            {"stream": "gyro", "kind": "spike", "start_s": 1, "magnitude": 1, "value": 2},
            "only for kind=stuck",
        ),
    ],
)
def test_fault_config_errors_name_the_key(event: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        FaultInjection("bad", [event])


def test_every_fault_preset_hits_its_stream_only() -> None:
    log = _corridor()
    for name in _options("faults"):
        injection = _load("faults", name)
        faulty = injection.apply(log)
        changed = {
            s
            for s in log.streams
            if not np.array_equal(faulty.streams[s].values, log.streams[s].values, equal_nan=True)
        }
        expected = {e.stream for e in injection.events}
        assert changed == expected, name
    assert {f"{s}_{k}" for s in log.streams for k in ("stuck", "spike")} | {"none"} == set(
        _options("faults")
    )


@pytest.mark.slow
def test_no_reading_of_a_shipped_scenario_grade_or_real_log_is_implausible(real_datasets) -> None:
    check = _load("plausibility", "default")
    gate = _load("gating", "field_strength")
    without_stuck_test = replace(gate, stuck_compass_tolerance_deg=None)
    for scenario_name in _options("scenario"):
        scenario = _load("scenario", scenario_name)
        truth = scenario.generate_truth()
        for grade in _options("sensors"):
            log = simulate(scenario, _load("sensors", grade), runs=4, seed=11, truth=truth)
            _, removed = check.apply(log)
            assert all(int(c.sum()) == 0 for c in removed.values()), (scenario_name, grade, removed)
            _, accepted = gate.magnetometer_decisions(log)
            _, accepted_without = without_stuck_test.magnetometer_decisions(log)
            np.testing.assert_array_equal(
                accepted, accepted_without, err_msg=f"{scenario_name}/{grade}"
            )
    for dataset in ("jackal_test2", "librsf_indoor_uwb"):
        _, load = instantiate_dataset(OmegaConf.load(config_dir() / "dataset" / f"{dataset}.yaml"))
        _, removed = check.apply(load())
        assert all(int(c.sum()) == 0 for c in removed.values()), (dataset, removed)


def _job(*overrides: str):
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        return run(compose(config_name="config", overrides=["mc.runs=3", *overrides]))["results"]


CHECKS_OFF = ("plausibility=none", "gating.stuck_compass_tolerance_deg=null")


@pytest.mark.slow
def test_the_checks_catch_what_passed_the_gates() -> None:
    """The two faults of the issue: a 1e6 m/s encoder spike and a compass stuck at a constant."""
    clean = _job()["final_err_m"].mean()
    spike_on = _job("faults=encoders_spike")
    spike_off = _job("faults=encoders_spike", *CHECKS_OFF)
    assert (spike_on["implausible_encoders"] == 5).all()  # the 50 ms glitch: 5 samples per run
    assert spike_on["final_err_m"].mean() == pytest.approx(clean, abs=0.01)
    assert spike_off["final_err_m"].min() > 1000.0 and spike_off["diverged"].all()
    stuck_on = _job("faults=compass_stuck")
    stuck_off = _job("faults=compass_stuck", *CHECKS_OFF)
    assert stuck_on["final_err_m"].mean() < 0.2 and not stuck_on["diverged"].any()
    assert stuck_off["final_err_m"].mean() > 2.0
    # the stuck compass is rejected by the gate: fewer accepted readings than without the test
    assert (stuck_on["compass_accept_rate"] < stuck_off["compass_accept_rate"]).all()


def test_plausibility_counts_are_columns_of_the_results() -> None:
    table = _job("faults=gyro_spike", "scheme=dead_reckoning")
    assert (table["implausible_gyro"] == 5).all()
    assert (table[["implausible_encoders", "implausible_compass"]] == 0).all().all()
    assert set(table["faults"]) == {"gyro_spike"} and set(table["plausibility"]) == {"default"}


def test_stuck_compass_test_of_the_gate() -> None:
    """A compass that repeats its value while the field turns, or disagrees with it, is rejected."""
    gate = _load("gating", "field_strength")
    t = np.arange(40) / 10.0
    yaw = np.where(t < 1.0, 0.0, 0.5 * (t - 1.0))  # stands still, then turns at 0.5 rad/s
    field = np.stack([np.cos(-yaw), np.sin(-yaw), np.zeros_like(yaw)], axis=-1)[None] * 2e-5
    healthy = gate.compass_follows_field(t, yaw[None], field)
    assert healthy.all()
    hung = yaw.copy()
    hung[15:] = yaw[15]  # hangs at t = 1.5 s while the robot keeps turning
    accepted = gate.compass_follows_field(t, hung[None], field)[0]
    turned = np.degrees(yaw - yaw[15])
    assert accepted[:16].all()
    np.testing.assert_array_equal(accepted[16:], turned[16:] <= 10.0)
    jumped = yaw + np.where((t > 2.0) & (t < 2.5), 1.2, 0.0)  # a wrong value, 69° off
    accepted = gate.compass_follows_field(t, jumped[None], field)[0]
    assert np.flatnonzero(~accepted).tolist() == np.flatnonzero((t > 2.0) & (t < 2.5)).tolist()
