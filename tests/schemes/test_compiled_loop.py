"""The compiled filtering loop (``filter.compiled_loop``, fusion_arch/schemes/compiled.py) gives
the Estimate of the Python loop, its reference, to round-off; and it is used only where it
reproduces that loop."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from omegaconf import OmegaConf
from scheme_support import CONF, FILTERED, component, simulated

from fusion_arch.experiment import instantiate_scheme
from fusion_arch.schemes.base import FilterSettings
from fusion_arch.tuning import Tuning, matched_tuning

#: the Estimate's arrays the two loops must agree on
ARRAYS = (
    "t",
    "pose",
    "update_t",
    "pose_covariance",
    "parameters",
    "parameter_std",
    "nis",
    "nis_dof",
)


def _scheme(
    name: str,
    compiled: bool,
    rate_hz: float = 10.0,
    gating: str = "field_strength",
    sensors: str = "mems_2012",
    tuning: Tuning | None = None,
    **settings,
):
    return instantiate_scheme(
        OmegaConf.load(CONF / "scheme" / f"{name}.yaml"),
        FilterSettings.from_config(rate_hz, compiled_loop=compiled, **settings),
        component("gating", gating),
        component("sensors", sensors),
        tuning,
    )


#: the schemes with a compiled loop
COMPILED = (
    "indirect_feedback",
    "direct_filter",
    "invariant_ekf",
    "indirect_feedforward",
    "direct_prefilter",
)


def _assert_same_estimate(log, name: str, **options) -> None:
    reference = _scheme(name, False, **options)
    compiled = _scheme(name, True, **options)
    assert compiled.compiled_loop(compiled.gating) is not None
    compiled.prepare()  # the loop's warm-up call (its own argument list) runs too
    expected, actual = reference.run(log), compiled.run(log)
    for field in ARRAYS:
        np.testing.assert_allclose(
            getattr(actual, field), getattr(expected, field), rtol=1e-9, atol=1e-12, err_msg=field
        )
    np.testing.assert_array_equal(actual.degraded, expected.degraded)
    np.testing.assert_array_equal(actual.compass_accepted, expected.compass_accepted)
    np.testing.assert_array_equal(actual.compass_field_ok, expected.compass_field_ok)
    assert actual.counts == expected.counts
    assert actual.flags.keys() == expected.flags.keys()
    for flag, value in expected.flags.items():
        np.testing.assert_array_equal(actual.flags[flag], value)
    for count, value in expected.run_counts.items():
        np.testing.assert_array_equal(actual.run_counts[count], value)


@pytest.mark.parametrize("name", COMPILED)
@pytest.mark.parametrize("rate_hz", [1.0, 10.0, 100.0])
def test_compiled_loop_equals_the_python_loop_on_the_corridor(name: str, rate_hz: float) -> None:
    _assert_same_estimate(simulated("paper_corridor", "mems_2012", 3), name, rate_hz=rate_hz)


@pytest.mark.parametrize("name", COMPILED)
def test_compiled_loop_equals_the_python_loop_through_outages_and_the_chi2_gate(name: str) -> None:
    """Sensor dropouts and outages (every navigation fallback) and an innovation gate that
    rejects compass samples."""
    log = simulated("sensor_outage", "mems_2012", 2)
    assert np.any(np.isnan(log.streams["gyro"].values))
    _assert_same_estimate(log, name, gating="chi2", rate_hz=5.0)


@pytest.mark.parametrize("name", COMPILED)
def test_compiled_loop_equals_the_python_loop_with_decimated_records_and_bound_hits(
    name: str,
) -> None:
    """``record_every`` and parameter bounds tight enough to be hit at most updates."""
    log = simulated("umbmark_ccw", "mems_2012", 2)
    bounds = {"b_gyro": [-1e-4, 1e-4], "s_track": [-0.002, 0.002]}
    reference = _scheme(name, False, parameter_bounds=bounds)
    assert reference.run(log).counts["parameter_bound_hits"] > 10
    _assert_same_estimate(log, name, record_every=7, parameter_bounds=bounds)


@pytest.mark.parametrize("name", COMPILED)
def test_compiled_loop_equals_the_python_loop_with_a_gauss_markov_compass_bias(name: str) -> None:
    base = matched_tuning(component("sensors", "mems_2012"))
    tuning = replace(
        base,
        parameter_random_walk={**base.parameter_random_walk, "b_compass": 0.01},
        parameter_correlation_time_s={"b_compass": 30.0},
    )
    log = simulated("umbmark_cw", "mems_2012", 2)
    _assert_same_estimate(log, name, tuning=tuning, gating="chi2")


@pytest.mark.parametrize("name", COMPILED)
def test_compiled_loop_equals_the_python_loop_on_a_wheel_controller_robot(name: str) -> None:
    """Wheel-controller odometry at 10 Hz with an AHRS compass (the held-out-like grade)."""
    log = simulated("parking_lot_tour", "ugv_wheel_controller_ahrs", 1)
    _assert_same_estimate(
        log, name, gating="chi2", sensors="ugv_wheel_controller_ahrs", rate_hz=2.0
    )


@pytest.mark.parametrize("name", FILTERED)
def test_a_compiled_loop_is_used_only_where_it_reproduces_the_python_loop(name: str) -> None:
    scheme = _scheme(name, True)
    has_loop = scheme.compiled_loop(scheme.gating) is not None
    assert has_loop == (name in COMPILED)
    assert _scheme(name, False).filter_settings.compiled_loop is False
    for other in (
        _scheme(name, True, backend="filterpy"),
        _scheme(name, True, sequential_update=False),
    ):
        assert other.compiled_loop(other.gating) is None


#: each scheme's compiled loop (fusion_arch.schemes.compiled)
LOOPS = {
    "indirect_feedback": "indirect_feedback_loop",
    "invariant_ekf": "indirect_feedback_loop",
    "indirect_feedforward": "indirect_feedback_loop",
    "direct_filter": "direct_filter_loop",
    "direct_prefilter": "direct_prefilter_loop",
}


@pytest.mark.parametrize("name", COMPILED)
def test_timed_runs_use_the_compiled_version_prepare_loaded_also_on_a_frozen_log(name: str) -> None:
    """A worker reuses the previous job's simulation with its arrays frozen
    (``pipeline._read_only``); numba types a read-only array apart, so without the writable
    conversion (``jit.contiguous``) each loop compiled (or loaded) a second version inside the
    first timed run. Neither a fresh nor a frozen log may need a version ``prepare`` did not
    load, and both give the same Estimate."""
    from fusion_arch.pipeline import _read_only
    from fusion_arch.schemes import compiled as loops

    log = simulated("paper_corridor", "mems_2012", 2)
    scheme = _scheme(name, True)  # the paper study's field-strength gate
    scheme.prepare()  # loads the loop's one version (warm_up), outside any timed run
    loop = getattr(loops, LOOPS[name])
    versions = len(loop.signatures)
    expected = scheme.run(log)
    frozen = simulated("paper_corridor", "mems_2012", 2)
    _read_only(frozen, {})
    assert not frozen.streams["compass"].values.flags.writeable
    actual = scheme.run(frozen)
    assert len(loop.signatures) == versions
    np.testing.assert_array_equal(actual.pose, expected.pose)
