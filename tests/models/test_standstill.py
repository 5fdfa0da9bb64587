"""A robot standing still: wheels that read exactly zero carry no white speed noise
(``models.base.wheels_still``), which pins the gyro bias at rest (zero-rate update)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hydra.utils import instantiate
from omegaconf import OmegaConf

from fusion_arch.experiment import instantiate_scheme
from fusion_arch.models.base import STANDSTILL_SPEED_STD_M_PER_S, wheels_still
from fusion_arch.models.error_state import YawRateDifference
from fusion_arch.nav import preintegrate
from fusion_arch.nav.parameters import PARAMETER_NAMES
from fusion_arch.paths import config_dir
from fusion_arch.schemes.base import FilterSettings
from fusion_arch.simulation import simulate

GRADE = "ugv_wheel_controller_ahrs"
B_GYRO = PARAMETER_NAMES.index("b_gyro")


def _load(group: str, name: str, **overrides):
    cfg = OmegaConf.load(config_dir() / group / f"{name}.yaml")
    for key, value in overrides.items():
        OmegaConf.update(cfg, key, value)
    return instantiate(cfg)


@pytest.fixture(scope="module")
def still_start() -> dict:
    """umbmark_ccw (a still start) with the UGV grade, its controller reporting 0 at rest."""
    scenario = _load("scenario", "umbmark_ccw")
    return {
        reads_zero: simulate(
            scenario,
            _load("sensors", GRADE, **{"encoders.still_reads_zero": reads_zero}),
            runs=4,
            seed=11,
        )
        for reads_zero in (True, False)
    }


def test_a_block_stands_still_only_if_every_wheel_reads_exactly_zero(still_start) -> None:
    inputs = preintegrate(still_start[True])
    first = inputs.block(0, 5)
    assert np.all(wheels_still(first))
    moving = inputs.block(inputs.time.size // 2, inputs.time.size // 2 + 5)
    assert not np.any(wheels_still(moving))
    one_nonzero = replace(first, encoder_left=first.encoder_left.copy())
    one_nonzero.encoder_left[0, 2] = 1e-9
    assert list(wheels_still(one_nonzero)) == [False, True, True, True]
    none_available = replace(first, encoder_available=np.zeros_like(first.encoder_available))
    assert not np.any(wheels_still(none_available))
    # noisy readings at rest (no still_reads_zero) are not a standstill
    assert not np.any(wheels_still(preintegrate(still_start[False]).block(0, 5)))


def test_the_yaw_rate_row_at_rest_is_the_gyro_noise_alone(still_start) -> None:
    inputs = preintegrate(still_start[True])
    block = inputs.block(0, 5)
    parameters = np.zeros((4, len(PARAMETER_NAMES)))
    gyro, white, track = 3.5e-4, 0.01, 0.55
    model = YawRateDifference(gyro, 0.0, white)
    variance = model.variance(block, track, parameters, np.ones(4, dtype=bool))[:, 0]
    span = float(np.sum(block.dt))
    standstill = 2 * STANDSTILL_SPEED_STD_M_PER_S**2 * np.mean(block.dt) / (track**2 * span)
    np.testing.assert_allclose(variance, gyro**2 / span + standstill, rtol=1e-12)
    moving = 2 * white**2 * np.mean(block.dt) / (track**2 * span)
    assert moving > 1000 * standstill


@pytest.mark.parametrize("scheme", ["indirect_feedback", "direct_filter"])
def test_a_still_start_pins_the_gyro_bias(scheme: str, still_start) -> None:
    """After the still start (≥ 1 s) the gyro bias is known to about the gyro's own noise over
    it, N/√T, and the truth lies within 3 σ; noisy readings at rest leave it near the prior."""
    sensors = _load("sensors", GRADE)
    arw = sensors["gyro"].angle_random_walk_rad_per_sqrt_s
    results = {}
    for reads_zero, log in still_start.items():
        filt = instantiate_scheme(
            OmegaConf.load(config_dir() / "scheme" / f"{scheme}.yaml"),
            FilterSettings.from_config(10.0, "numpy", True),
            _load("gating", "chi2"),
            sensors,
        )
        estimate = filt.run(log)
        still_until = float(log.truth.t[np.flatnonzero(log.truth.v > 0)[0]])
        update = int(np.searchsorted(estimate.update_t, still_until)) - 1
        std = estimate.parameter_std[:, update, B_GYRO]
        error = estimate.parameters[:, update, B_GYRO] - log.truth.sensor_parameters["b_gyro"]
        results[reads_zero] = std
        if reads_zero:
            assert np.all(std < 2.0 * arw / np.sqrt(still_until)), std
            assert np.all(np.abs(error) < 3.0 * std), (error, std)
    assert np.all(results[False] > 3.0 * results[True])
