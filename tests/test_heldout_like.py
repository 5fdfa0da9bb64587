"""The held-out-like study's must-show (issue 9), on the simulated held-out-like scenario.

``experiment=heldout_like`` with the drifting gyro (``sensors=ugv_heldout_drift``): 20 runs of
the 10-minute car-park tour, each identified from its own streams (``tuning=identified``) and
scored against its own simulated GPS, SE(2)-aligned, as a recorded log is. Indirect feedback with
the compass-bias state must reach an ATE at least 30 % below odometry + integrated gyro's.
Measured (``fusion-arch -m experiment=heldout_like sensors=ugv_heldout_drift
scheme=indirect_feedback,odometry_gyro``): 1.90 m against 2.92 m (−35 %); 2.06 m (−29 %) while
identification read the drifting gyro's τ³ growth as a compass disturbance. The truth itself
scores 1.73 m against this GPS (1 m white noise and a 0.8 m Gauss–Markov bias), the floor no
estimate goes below.
"""

from __future__ import annotations

import pytest
from hydra import compose, initialize_config_module

from fusion_arch.experiment import run
from fusion_arch.paths import CONFIG_MODULE


def _mean_ate_m(tmp_path, scheme: str) -> float:
    overrides = [
        "experiment=heldout_like",
        "sensors=ugv_heldout_drift",
        f"scheme={scheme}",
        f"output.dir={tmp_path / scheme}",
    ]
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        result = run(compose(config_name="config", overrides=overrides))
    table = result["results"]
    assert len(table) == 20 and not table["diverged"].any()
    return float(table["ate_rmse_m"].mean())


@pytest.mark.slow
def test_indirect_feedback_beats_odometry_gyro_by_30_percent_on_the_heldout_like_scenario(
    tmp_path,
) -> None:
    feedback = _mean_ate_m(tmp_path, "indirect_feedback")
    odometry_gyro = _mean_ate_m(tmp_path, "odometry_gyro")
    assert feedback <= 0.7 * odometry_gyro, (feedback, odometry_gyro)
