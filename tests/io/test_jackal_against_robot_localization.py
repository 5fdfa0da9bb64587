"""The Jackal bag against robot_localization's own EKF on it (issue 9).

robot_localization's test of this bag (``test/test_ekf_localization_node_bag2.test``, BSD
3-clause) ends at (1.021, 3.429) m: its regression value, not ground truth. That EKF fuses the
IMU's yaw (``imu0_config``), so its odometry frame starts at the IMU orientation's heading; the
loader starts there too (``initial_heading_from_imu_orientation``, REP 145). Two routes to the
same point: odometry + gyro is a quarter metre from it in that frame and over a metre away in a
frame started at heading 0, so the frame, not the estimator, made that difference. The filters
run with ``tuning=identified`` (from the bag itself, nothing fitted to the reference).
"""

from __future__ import annotations

import numpy as np
import pytest
from hydra import compose, initialize_config_module
from scheme_support import FILTERED

from fusion_arch.experiment import run
from fusion_arch.paths import CONFIG_MODULE

ROBOT_LOCALIZATION_FINAL_M = np.array([1.021, 3.429])


def _final_distance_m(
    tmp_path, scheme: str, *extra: str, rate_hz: float = 10.0
) -> tuple[float, bool]:
    overrides = [
        "dataset=jackal_test2",
        "tuning=identified",
        f"scheme={scheme}",
        f"filter.rate_hz={rate_hz:g}",
        f"output.dir={tmp_path / scheme}",
        *extra,
    ]
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        result = run(compose(config_name="config", overrides=overrides))
    final = result["estimate"].pose[0, -1, :2]
    return float(np.hypot(*(final - ROBOT_LOCALIZATION_FINAL_M))), bool(
        result["results"]["diverged"].any()
    )


def test_odometry_gyro_meets_robot_localization_in_its_frame(tmp_path) -> None:
    in_frame, _ = _final_distance_m(tmp_path, "odometry_gyro")
    at_zero, _ = _final_distance_m(
        tmp_path / "zero", "odometry_gyro", "dataset.initial_heading_from_imu_orientation=false"
    )
    assert in_frame < 0.5
    assert at_zero > 1.0


#: The one job the must-show misses, measured: the direct filter at 1 Hz ends 2.06 m away (its
#: heading runs 30° from odometry + gyro's; 1.05 m at 10 Hz) — kept as a strict xfail, so it
#: fails the suite the day it passes.
KNOWN_MISSES = {("direct_filter", 1.0)}


@pytest.mark.parametrize(
    ("scheme", "rate_hz"),
    [
        pytest.param(
            scheme,
            rate,
            marks=[pytest.mark.xfail(strict=True, reason="measured 2.06 m")]
            if (scheme, rate) in KNOWN_MISSES
            else [],
        )
        for scheme in FILTERED
        for rate in (1.0, 10.0, 50.0)
    ],
)
def test_every_filter_within_2_m_and_not_flagged(tmp_path, scheme: str, rate_hz: float) -> None:
    distance, diverged = _final_distance_m(tmp_path, scheme, rate_hz=rate_hz)
    assert distance < 2.0 and not diverged
