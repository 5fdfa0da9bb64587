"""The scenario library conf/scenario/*.yaml: every file instantiates; each variant does its job."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hydra.utils import instantiate
from omegaconf import OmegaConf

from fusion_arch.log import STREAM_COLUMNS
from fusion_arch.scenarios import MagneticEnvironment, Scenario, SlipZone

SCENARIO_FILES = sorted((Path(__file__).resolve().parents[2] / "conf" / "scenario").glob("*.yaml"))
EXPECTED = {
    "paper_corridor",
    "umbmark_cw",
    "umbmark_ccw",
    "figure_eight",
    "waypoint_tour",
    "slip_patch",
    "sensor_outage",
}


def test_the_library_holds_the_designed_scenarios():
    assert EXPECTED <= {p.stem for p in SCENARIO_FILES}


@pytest.mark.parametrize("path", SCENARIO_FILES, ids=[p.stem for p in SCENARIO_FILES])
def test_every_scenario_yaml_instantiates_and_generates_a_finite_truth(library, path):
    direct = instantiate(OmegaConf.load(path))
    assert isinstance(direct, Scenario)
    assert isinstance(direct.magnetic_environment, MagneticEnvironment)
    assert direct.name == path.stem
    scenario, truth = library(path.stem)
    truth.validate()
    for field in truth.ARRAY_FIELDS:
        assert np.all(np.isfinite(getattr(truth, field))), field
    assert truth.magnetic_disturbance.dtype == bool
    assert np.all(np.abs(truth.pose[:, 2]) <= math.pi)
    assert not truth.sensor_parameters
    # a still start (≥ 1 s) and an end at rest
    still = int(scenario.truth_rate_hz)
    assert np.all(truth.v[:still] == 0.0) and np.all(truth.omega[:still] == 0.0)
    assert truth.v[-1] == 0.0 and truth.omega[-1] == 0.0
    np.testing.assert_array_equal(truth.pose[0], scenario.initial_pose)
    # the paper's TOM3D-sized robot indoors, a Husky-sized one outdoors (parking_lot_tour)
    assert scenario.nominal_track_width_m == pytest.approx(
        0.55 if path.stem == "parking_lot_tour" else 0.40
    )
    for stream in scenario.sensor_outages:
        assert stream in STREAM_COLUMNS


def test_paper_corridor(library):
    """7 m at 0.28 m/s ≈ 25 s along the wall; ferromagnetic sources disturb part of the path.

    Measured: field 31.3–48.6 µT (start 48.0 µT, max change 16.6 µT), compass deviation up to
    8.0°, disturbed (> 2°) on 37 % of the path.
    """
    scenario, truth = library("paper_corridor")
    assert truth.distance_travelled() == pytest.approx(7.0, abs=1e-3)
    np.testing.assert_allclose(truth.pose[-1], [7.0, 0.0, 0.0], atol=1e-9)
    assert truth.v.max() == pytest.approx(0.28, abs=1e-9)
    moving = truth.v > 0
    motion_s = moving.sum() / scenario.truth_rate_hz
    assert 25.0 <= motion_s <= 26.0  # 7/0.28 = 25 s plus 0.28/0.5 s for the speed ramps
    cruise = np.abs(truth.v - 0.28) < 1e-9
    assert cruise.sum() / scenario.truth_rate_hz > 24.0
    env = scenario.magnetic_environment
    assert 3 <= len(env.dipoles) <= 4
    xy = truth.pose[:, :2]
    strength = env.field_strength(xy)
    deviation = np.degrees(np.abs(env.heading_deviation(xy)))
    assert 10e-6 <= np.max(np.abs(strength - strength[0])) <= 30e-6
    assert 4.0 <= deviation.max() <= 15.0
    assert not truth.magnetic_disturbance[0]
    assert 0.2 <= truth.magnetic_disturbance[moving].mean() <= 0.4
    # the sources stand at the left wall (y = +0.6 m), beside the path
    for dipole in env.dipoles:
        assert 0.5 <= dipole.position_m[1] <= 1.0 and 0.28 <= dipole.position_m[2] <= 1.0


def test_sensor_outage_scenario_declares_shared_outages(library):
    scenario, truth = library("sensor_outage")
    assert scenario.sensor_outages == {"gyro": [(8.0, 11.0)], "compass": [(12.0, 18.0)]}
    _, corridor = library("paper_corridor")
    np.testing.assert_array_equal(truth.pose, corridor.pose)


@pytest.mark.parametrize("name", ["umbmark_cw", "umbmark_ccw"])
def test_umbmark_has_no_outages_and_no_disturbance(library, name):
    scenario, truth = library(name)
    assert scenario.sensor_outages == {}
    assert not truth.magnetic_disturbance.any()


def test_waypoint_tour_lasts_minutes_and_visits_every_waypoint(library):
    scenario, truth = library("waypoint_tour")
    assert truth.t[-1] >= 300.0
    legs = [p for p in scenario.primitives if p.type_name == "waypoints"]
    assert len(legs) >= 2
    xy = truth.pose[:, :2]
    for leg in legs:
        for point in leg.points:
            assert np.min(np.hypot(*(xy - np.asarray(point)).T)) <= leg.goal_tolerance_m, point
    assert np.hypot(*(xy[-1] - np.asarray(legs[-1].points[-1]))) <= legs[-1].goal_tolerance_m
    assert truth.v.max() <= max(leg.speed_mps for leg in legs) + 1e-12
    assert len(scenario.magnetic_environment.dipoles) >= 4
    assert truth.magnetic_disturbance.any()


def test_pure_pursuit_turns_in_place_first_when_the_first_waypoint_is_behind():
    scenario = Scenario(
        "behind",
        [{"type": "waypoints", "points": [[2.0, 0.2], [3.0, 0.2]], "speed_mps": 0.3}],
        start_yaw_deg=170.0,
    )
    truth = scenario.generate_truth()
    first_move = int(np.argmax(truth.v > 0))
    assert first_move > 0
    assert (
        np.all(truth.omega[:first_move] <= 0.0) and truth.omega[:first_move].min() < 0
    )  # right turn
    bearing = math.atan2(0.2, 2.0)
    assert float(truth.pose[first_move, 2]) == pytest.approx(bearing, abs=1e-9)
    assert np.hypot(*(truth.pose[-1, :2] - [3.0, 0.2])) <= 0.15


def test_slip_patch_ground_motion_is_the_wheel_motion_scaled_inside_the_zone(library):
    scenario, truth = library("slip_patch")
    (zone,) = scenario.slip_zones
    inside = np.array([zone.contains(float(x), float(y)) for x, y in truth.pose[:-1, :2]] + [False])
    assert np.any(inside & (truth.wheel_v > 0)) and np.any(inside & (truth.wheel_omega != 0))
    assert np.any(~inside & (truth.wheel_v > 0))
    np.testing.assert_allclose(
        truth.v[inside], (1 - zone.slip_v) * truth.wheel_v[inside], rtol=1e-15, atol=0
    )
    np.testing.assert_allclose(
        truth.omega[inside], (1 - zone.slip_omega) * truth.wheel_omega[inside], rtol=1e-15, atol=0
    )
    np.testing.assert_array_equal(truth.v[~inside], truth.wheel_v[~inside])
    np.testing.assert_array_equal(truth.omega[~inside], truth.wheel_omega[~inside])
    dt = np.diff(truth.t)
    wheel_in = np.sum(truth.wheel_v[:-1][inside[:-1]] * dt[inside[:-1]])
    ground_in = np.sum(truth.v[:-1][inside[:-1]] * dt[inside[:-1]])
    assert ground_in == pytest.approx((1 - zone.slip_v) * wheel_in, rel=1e-12)
    assert truth.distance_travelled() < np.sum(truth.wheel_v[:-1] * dt)
    # the turn happens on the patch: the ground heading falls short of the commanded 90°
    assert float(truth.pose[-1, 2]) == pytest.approx((1 - zone.slip_omega) * math.pi / 2, abs=1e-9)


def test_slip_zone_from_config_rejects_bad_zones():
    with pytest.raises(ValueError, match="x_min_m < x_max_m"):
        SlipZone.from_config({"x_min_m": 1.0, "x_max_m": 0.0, "y_min_m": 0.0, "y_max_m": 1.0})
    with pytest.raises(ValueError, match="slip_v"):
        SlipZone.from_config(
            {"x_min_m": 0.0, "x_max_m": 1.0, "y_min_m": 0.0, "y_max_m": 1.0, "slip_v": 1.0}
        )
    with pytest.raises(ValueError, match="unknown slip zone keys"):
        SlipZone.from_config(
            {"x_min_m": 0.0, "x_max_m": 1.0, "y_min_m": 0.0, "y_max_m": 1.0, "slip": 0.1}
        )
