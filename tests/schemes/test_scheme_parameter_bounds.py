"""Physical parameter bounds (``filter.parameter_bounds``): the projection step of the one
filtering loop, in every filtering scheme (fusion_arch/nav/parameter_bounds.py)."""

from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf
from scheme_support import CONF, FILTERED, component, make_scheme, simulated

from fusion_arch.experiment import instantiate_scheme
from fusion_arch.nav.parameter_bounds import DEFAULT_PARAMETER_BOUNDS, ParameterBounds
from fusion_arch.nav.parameters import PARAMETER_NAMES
from fusion_arch.schemes.base import FilterSettings, SchemeError
from fusion_arch.tuning import matched_tuning

B_GYRO = PARAMETER_NAMES.index("b_gyro")
#: every bound dropped: biases unbounded, scale factors only kept above −1 (1 + s > 0)
UNBOUNDED = {
    name: ([-1.0 + 1e-12, np.inf] if name.startswith("s_") else None) for name in PARAMETER_NAMES
}


def _scheme(name: str, bounds: dict, sensors: str = "mems_2012", rate_hz: float = 10.0):
    return instantiate_scheme(
        OmegaConf.load(CONF / "scheme" / f"{name}.yaml"),
        FilterSettings.from_config(rate_hz, "numpy", True, parameter_bounds=bounds),
        component("gating", "field_strength"),
        component("sensors", sensors),
    )


def _holds(name: str, parameter: str) -> bool:
    layout = make_scheme(name).description().state
    return layout.has(parameter) or layout.has(f"d{parameter}")


def test_the_defaults_are_the_configured_ones_and_an_entry_can_be_replaced_or_removed() -> None:
    configured = OmegaConf.to_container(OmegaConf.load(CONF / "filter" / "default.yaml"))
    bounds = ParameterBounds.from_mapping(configured["parameter_bounds"])
    default = ParameterBounds.physical()
    np.testing.assert_array_equal(bounds.lower, default.lower)
    np.testing.assert_array_equal(bounds.upper, default.upper)
    assert default.interval("b_compass") == (-np.inf, np.inf)
    for name, interval in DEFAULT_PARAMETER_BOUNDS.items():
        assert default.interval(name) == interval
    changed = ParameterBounds.from_mapping({"b_gyro": [-0.1, 0.2], "b_acc_x": None})
    assert changed.interval("b_gyro") == (-0.1, 0.2)
    assert changed.interval("b_acc_x") == (-np.inf, np.inf)
    assert changed.interval("s_left") == DEFAULT_PARAMETER_BOUNDS["s_left"]


@pytest.mark.parametrize(
    ("bounds", "message"),
    [
        ({"b_gyr": [-1, 1]}, "filter.parameter_bounds.b_gyr: unknown sensor parameter; allowed:"),
        ({"b_gyro": 0.1}, "filter.parameter_bounds.b_gyro must be [low, high]"),
        ({"b_gyro": [0.1]}, "filter.parameter_bounds.b_gyro must be [low, high]"),
        ({"b_gyro": ["a", "b"]}, "filter.parameter_bounds.b_gyro must be [low, high]"),
        ({"b_gyro": [0.1, -0.1]}, "filter.parameter_bounds.b_gyro needs low < high"),
        ({"s_left": None}, "filter.parameter_bounds.s_left: a scale factor needs low > -1"),
        ({"s_gyro": [-1.0, 0.5]}, "filter.parameter_bounds.s_gyro: a scale factor needs low > -1"),
    ],
)
def test_a_bad_bound_is_refused_in_one_line(bounds: dict, message: str) -> None:
    with pytest.raises(SchemeError) as caught:
        FilterSettings.from_config(10.0, parameter_bounds=bounds)
    assert str(caught.value).startswith(message) and "\n" not in str(caught.value)


def test_the_whole_bounds_node_set_to_null_is_refused_in_one_line(tmp_path) -> None:
    from cli_support import fusion_arch

    result = fusion_arch("filter.parameter_bounds=null", f"output.dir={tmp_path}")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "filter.parameter_bounds=null would not say which bounds to drop" in result.stderr


def test_a_prior_outside_its_bound_is_refused_before_the_first_update() -> None:
    log = simulated("paper_corridor", "mems_2012", 1)
    scheme = _scheme("indirect_feedback", {"s_track": [0.5, 1.0]})
    with pytest.raises(SchemeError, match=r"prior mean of s_track, 0, lies outside"):
        scheme.run(log)


@pytest.mark.parametrize("name", [s for s in FILTERED if _holds(s, "b_gyro")])
def test_every_estimate_stays_inside_a_tight_bound_and_each_clip_is_counted(name: str) -> None:
    """A gyro-bias bound of ±20 µrad/s around the prior mean, far tighter than the simulated
    biases (mems_2012: σ ≈ 9 mrad/s): every recorded estimate lies inside it, some were clipped,
    and the counts add up per run (to round-off: an indirect scheme's estimate is the nominal
    parameters plus the clipped error)."""
    log = simulated("paper_corridor", "mems_2012", 3)
    prior = matched_tuning(component("sensors", "mems_2012")).priors["b_gyro"].mean
    bound = [prior - 2e-5, prior + 2e-5]
    estimate = _scheme(name, {"b_gyro": bound}).run(log)
    b_gyro = estimate.parameters[..., B_GYRO]
    eps = 1e-15  # an indirect scheme's estimate is nominal + (clipped − nominal)
    assert np.all((b_gyro >= bound[0] - eps) & (b_gyro <= bound[1] + eps))
    hits = estimate.run_counts["parameter_bound_hits"]
    assert hits.shape == (3,) and np.all(hits > 0)
    assert estimate.counts["parameter_bound_hits"] == int(hits.sum())
    free = _scheme(name, UNBOUNDED).run(log)
    assert np.abs(free.parameters[..., -1, B_GYRO] - prior).max() > 1e-3  # the bound did act
    assert np.all(free.run_counts["parameter_bound_hits"] == 0)


@pytest.mark.parametrize(
    "sensors", ["ideal", "mems_2012", "mems_2012_white_encoders", "mems_modern"]
)
@pytest.mark.parametrize("name", FILTERED)
def test_the_default_bounds_never_act_on_a_healthy_filter(name: str, sensors: str) -> None:
    """Two routes: every filtering scheme with the default bounds and with none gives the same
    estimate to the last bit on the corridor with every shipped grade, and counts no clip."""
    log = simulated("paper_corridor", sensors, 2)
    bounded = _scheme(name, {}, sensors).run(log)
    free = _scheme(name, UNBOUNDED, sensors).run(log)
    assert np.all(bounded.run_counts["parameter_bound_hits"] == 0)
    np.testing.assert_array_equal(bounded.pose, free.pose)
    np.testing.assert_array_equal(bounded.parameters, free.parameters)
