"""Every sensor grade in conf/sensors instantiates and simulates; the grades are ordered."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from fusion_arch.log import SENSOR_PARAMETERS, STREAM_COLUMNS, SensorLog
from fusion_arch.sensors import ParameterPrior, SensorSuite

TRACK_WIDTH_M = 0.4
SENSOR_CONF_DIR = Path(__file__).resolve().parents[2] / "conf" / "sensors"
GRADE_FILES = sorted(SENSOR_CONF_DIR.glob("*.yaml"))


def _load(name: str) -> SensorSuite:
    return instantiate(OmegaConf.load(SENSOR_CONF_DIR / f"{name}.yaml"))


def _composed(name: str) -> DictConfig:
    """The grade as Hydra composes it: a grade may build on another through its defaults list."""
    with initialize_config_dir(config_dir=str(SENSOR_CONF_DIR.parent), version_base=None):
        return compose("config", overrides=[f"sensors={name}"]).sensors


def test_the_three_grades_exist() -> None:
    assert {p.stem for p in GRADE_FILES} >= {"ideal", "mems_2012", "mems_modern"}


@pytest.mark.parametrize("path", GRADE_FILES, ids=lambda p: p.stem)
def test_grade_instantiates_and_simulates_a_short_truth(
    path: Path, truth_builder, disturbed_environment
) -> None:
    config = _composed(path.stem)
    assert config.name == path.stem and config._convert_ == "all"
    suite = instantiate(config)
    assert isinstance(suite, SensorSuite) and suite.name == path.stem
    truth = truth_builder(3.0, speed_m_per_s=0.28, omega_rad_per_s=0.3)
    streams, parameters, tracks = suite.simulate(
        truth, disturbed_environment, TRACK_WIDTH_M, seed=1, run_indices=range(4)
    )
    assert set(streams) == set(suite.sensors)
    expected_parameters = {p for p, stream in SENSOR_PARAMETERS.items() if stream in streams}
    assert set(parameters) == expected_parameters == set(suite.parameter_priors())
    assert all(isinstance(p, ParameterPrior) for p in suite.parameter_priors().values())
    for name, stream in streams.items():
        model = suite[name]
        assert stream.values.shape == (4, stream.t.size, len(STREAM_COLUMNS[name][0]))
        assert stream.t.size >= 0.9 * 3.0 * model.rate_hz
        assert {"rate_hz", "latency_s", "averaging"} <= set(stream.attrs)
        assert model.measurement_noise_std().shape == (len(STREAM_COLUMNS[name][0]),)
        assert np.mean(stream.valid) > 0.95
    log = SensorLog(
        streams=streams,
        initial_pose=truth.pose[0],
        nominal_track_width_m=TRACK_WIDTH_M,
        truth=truth.with_parameters(parameters, tracks),
    )
    assert log.runs == 4


def test_stream_attrs_are_json_serialisable(truth_builder, disturbed_environment, tmp_path) -> None:
    suite = _load("mems_2012")
    truth = truth_builder(1.0, speed_m_per_s=0.2)
    streams, parameters, tracks = suite.simulate(
        truth, disturbed_environment, TRACK_WIDTH_M, seed=0, run_indices=[0]
    )
    log = SensorLog(
        streams=streams,
        initial_pose=truth.pose[0],
        nominal_track_width_m=TRACK_WIDTH_M,
        truth=truth.with_parameters(parameters, tracks),
    )
    loaded = SensorLog.load(log.save(tmp_path / "log.npz"))
    assert loaded.streams["compass"].attrs["resolution_deg"] == 1.0
    assert loaded.streams["encoders"].attrs["tick_length_m"] == pytest.approx(0.000196)
    assert loaded.streams["gyro"].attrs["parameter_priors"]["b_gyro"]["std"] == pytest.approx(
        np.radians(0.5), rel=1e-4
    )


def test_mems_2012_has_paper_era_magnitudes() -> None:
    suite = _load("mems_2012")
    priors = suite.parameter_priors()
    assert 0.01 <= priors["s_left"].std <= 0.02 and 0.01 <= priors["s_right"].std <= 0.02
    assert priors["s_track"].std == pytest.approx(0.02)
    assert np.degrees(priors["b_gyro"].std) == pytest.approx(0.5, rel=1e-3)
    assert 0.03 <= np.degrees(suite["gyro"].angle_random_walk_rad_per_sqrt_s) <= 0.05
    assert priors["s_gyro"].std == pytest.approx(0.01)
    assert 0.02 <= priors["b_acc_x"].std <= 0.05 and 0.02 <= priors["b_acc_y"].std <= 0.05
    assert np.degrees(priors["b_compass"].std) == pytest.approx(2.0, rel=1e-3)
    assert 1.0 <= suite["compass"].noise_std_deg <= 2.0 and suite["compass"].resolution_deg in (
        0.1,
        1.0,
    )
    for name in ("encoders", "gyro", "accelerometer"):
        assert suite[name].rate_hz == 100.0
    assert (
        suite["compass"].rate_hz == pytest.approx(10.0)
        and 10.0 <= suite["magnetometer"].rate_hz <= 50.0
    )
    assert all(
        0 < m.dropout_probability < 0.01 and m.latency_s < 0.05 for m in suite.sensors.values()
    )


def test_modern_grade_is_three_to_ten_times_better_than_2012() -> None:
    old, new = _load("mems_2012"), _load("mems_modern")
    old_priors, new_priors = old.parameter_priors(), new.parameter_priors()
    for name in SENSOR_PARAMETERS:
        assert 3.0 <= old_priors[name].std / new_priors[name].std <= 10.0, name
    assert (
        3.0
        <= old["gyro"].angle_random_walk_rad_per_sqrt_s
        / new["gyro"].angle_random_walk_rad_per_sqrt_s
        <= 10.0
    )
    assert 3.0 <= old["compass"].noise_std_deg / new["compass"].noise_std_deg <= 10.0
    assert 3.0 <= old["magnetometer"].noise_std_T / new["magnetometer"].noise_std_T <= 10.0
    for name in old.sensors:
        assert np.all(new[name].measurement_noise_std() < old[name].measurement_noise_std()), name
