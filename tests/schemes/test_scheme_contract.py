"""Contract battery every scheme in conf/scheme/ must pass (after scikit-learn's estimator checks).

A new scheme (one module + one YAML) is picked up here without edits.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scheme_support import FILTERED, SCHEMES, make_scheme, simulated

from fusion_arch.angles import wrap_angle
from fusion_arch.estimate import Estimate
from fusion_arch.schemes.base import SchemeError
from fusion_arch.truth_sampling import pose_at


def _arrays(est: Estimate) -> dict[str, np.ndarray]:
    return {k: v for k, v in est.__dict__.items() if isinstance(v, np.ndarray)}


@pytest.fixture(scope="module")
def corridor():
    return simulated("paper_corridor", "mems_2012", 3)


@pytest.mark.parametrize("name", SCHEMES)
def test_shapes_finiteness_and_covariance(name: str, corridor) -> None:
    scheme = make_scheme(name)
    est = scheme.run(corridor)
    est.validate()
    assert est.runs == 3 and est.scheme == name
    assert est.description == scheme.description()
    assert np.all(np.isfinite(est.pose)) and np.all(np.isfinite(est.parameters))
    assert np.all(np.abs(est.pose[..., 2]) <= np.pi)
    cov = est.pose_covariance
    np.testing.assert_allclose(cov, np.swapaxes(cov, -1, -2), atol=1e-15)
    if cov.size:
        assert np.all(np.linalg.eigvalsh(cov) > -1e-12)
    assert est.t[0] >= corridor.start_time - 0.02 and est.t[-1] <= corridor.end_time + 1e-9
    assert {"navigation", "filter", "total"} <= set(est.timing)


@pytest.mark.parametrize("name", SCHEMES)
def test_deterministic_and_blind_to_truth(name: str, corridor) -> None:
    a = make_scheme(name).run(corridor)
    b = make_scheme(name).run(corridor.without_truth())
    for key, value in _arrays(a).items():
        np.testing.assert_array_equal(value, _arrays(b)[key], err_msg=key)


@pytest.mark.parametrize("name", SCHEMES)
def test_batch_of_k_equals_k_single_runs(name: str, corridor) -> None:
    batch = make_scheme(name).run(corridor)
    for r in range(corridor.runs):
        single = make_scheme(name).run(corridor.select_runs([r]))
        np.testing.assert_allclose(single.pose[0], batch.pose[r], rtol=0, atol=1e-9)
        np.testing.assert_allclose(single.parameters[0], batch.parameters[r], rtol=0, atol=1e-9)


@pytest.mark.parametrize("missing", ["compass", "accelerometer", "gyro", "magnetometer"])
@pytest.mark.parametrize("name", SCHEMES)
def test_runs_without_an_optional_stream(name: str, missing: str, corridor) -> None:
    log = replace(corridor, streams={k: v for k, v in corridor.streams.items() if k != missing})
    gating = "none" if missing == "magnetometer" else "field_strength"
    est = make_scheme(name, gating=gating).run(log)
    est.validate()
    assert np.all(np.isfinite(est.pose))
    assert not est.compass_accepted.any() or missing != "compass"


@pytest.mark.parametrize("name", SCHEMES)
def test_missing_required_stream_fails_before_starting(name: str, corridor) -> None:
    log = replace(corridor, streams={k: v for k, v in corridor.streams.items() if k != "encoders"})
    with pytest.raises(
        SchemeError, match=r"needs the stream\(s\) encoders, which this log lacks"
    ) as info:
        make_scheme(name).run(log)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("name", FILTERED)
def test_magnetometer_gate_without_magnetometer_fails_clearly(name: str, corridor) -> None:
    """A gate without a χ² fallback refuses a log without magnetometer (one line)."""
    log = replace(
        corridor, streams={k: v for k, v in corridor.streams.items() if k != "magnetometer"}
    )
    with pytest.raises(SchemeError, match="needs a magnetometer stream"):
        make_scheme(name, gating="inclination").run(log)


@pytest.mark.parametrize("name", FILTERED)
def test_field_strength_gate_without_magnetometer_is_its_chi2_fallback(name: str, corridor) -> None:
    """The shipped field-strength gate on an AHRS-only log: the χ² gate at its fallback
    probability (0.99, as gating=chi2), reading for reading."""
    log = replace(
        corridor, streams={k: v for k, v in corridor.streams.items() if k != "magnetometer"}
    )
    fallback = make_scheme(name, gating="field_strength").run(log)
    chi2 = make_scheme(name, gating="chi2").run(log)
    np.testing.assert_array_equal(fallback.compass_accepted, chi2.compass_accepted)
    np.testing.assert_allclose(fallback.pose, chi2.pose, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", FILTERED)
def test_filter_rate_above_sensor_rate_is_refused(name: str, corridor) -> None:
    with pytest.raises(
        SchemeError, match=r"exceeds the sensor rate 100 Hz; allowed: 1 Hz up to the sensor rate"
    ):
        make_scheme(name, rate_hz=200.0).run(corridor)


@pytest.mark.parametrize("name", SCHEMES)
def test_sensor_outage_is_carried_through_and_marked(name: str) -> None:
    log = simulated("sensor_outage", "mems_2012", 2)
    est = make_scheme(name).run(log)
    assert np.all(np.isfinite(est.pose))
    start, end = log.streams["gyro"].t[np.argmax(np.diff(log.streams["gyro"].t))], None
    gap = np.diff(log.streams["gyro"].t).max()
    end = start + gap
    inside = (est.t > start + 0.2) & (est.t < end - 0.2)
    if "gyro" in make_scheme(name).streams:  # a scheme that never uses the gyro loses nothing
        assert np.all(est.degraded[:, inside]), "gyro outage not marked as degraded"


# --------------------------------------------------------------------- the ideal-sensor property
#: The direct schemes move the pose once per filter interval along one constant-curvature arc.
#: At 1 Hz on figure_eight the interval that spans the switch between the two circles blends two
#: curvatures (Δs²·|Δκ|/8-type): the architecture cannot reproduce truth there. Asserted as its
#: measured range (12.2 mm for both direct schemes), so the negative result cannot silently grow.
DIRECT_LIMIT_M = (0.010, 0.015)


def _ideal_cases():
    for name in SCHEMES:
        for rate in (1.0, 10.0, 100.0):
            for scenario in ("paper_corridor", "umbmark_ccw", "figure_eight"):
                yield pytest.param(name, rate, scenario, id=f"{name}-{rate:g}Hz-{scenario}")


@pytest.mark.parametrize(("name", "rate", "scenario"), list(_ideal_cases()))
def test_ideal_sensors_reproduce_truth(name: str, rate: float, scenario: str) -> None:
    log = simulated(scenario, "ideal", 1)
    scheme = make_scheme(name, sensors="ideal", rate_hz=rate)
    est = scheme.run(log)
    truth = pose_at(log.truth, est.t)
    position = np.linalg.norm(est.pose[0, :, :2] - truth[:, :2], axis=-1)
    heading = np.degrees(np.abs(wrap_angle(est.pose[0, :, 2] - truth[:, 2])))
    assert heading.max() < 0.01, f"heading error {heading.max():.3e} deg"
    direct = scheme.description().kind == "direct"
    if direct and rate == 1.0 and scenario == "figure_eight":
        low, high = DIRECT_LIMIT_M
        assert low <= position.max() <= high, f"position error {position.max():.4f} m"
    else:
        assert position.max() < 1e-3, f"position error {position.max():.3e} m"


@pytest.mark.parametrize("name", FILTERED)
def test_compass_rows_obey_the_magnetometer_test(name: str, corridor) -> None:
    """Every accepted compass reading passed the magnetometer test (the field-strength gate
    rejects part of the corridor), and none is accepted without the gate's magnetometer check."""
    est = make_scheme(name, gating="field_strength").run(corridor)
    assert not np.any(est.compass_accepted & ~est.compass_field_ok)
    assert (~est.compass_field_ok).sum() > 10 and est.compass_accepted.sum() > 10
    ungated = make_scheme(name, gating="none").run(corridor)
    assert ungated.compass_accepted.sum() > est.compass_accepted.sum()


@pytest.mark.parametrize("name", SCHEMES)
def test_description_matches_what_the_scheme_does(name: str, corridor) -> None:
    scheme = make_scheme(name)
    d = scheme.description()
    assert d.kind in ("direct", "indirect", "baseline")
    assert set(d.streams) >= set(scheme.required_streams)
    if d.kind == "baseline":
        assert d.state is None and not scheme.uses_filter
        return
    # the pose is a state group, or (pre-filter) a position group plus fused headings
    assert d.state.group("pose").size == 3 or d.state.group("position").size == 2
    est = scheme.run(corridor)
    assert est.pose_covariance.shape[1] == est.update_t.size > 0
    # the update's fixed rows are what the scheme declares (compass rows come on top)
    assert np.nanmax(est.nis_dof) >= len(d.measurement_rows)
