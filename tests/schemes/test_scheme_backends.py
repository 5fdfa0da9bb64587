"""The filter backend and the update form are implementation choices: they must not change a scheme.

Every scheme that uses a filter is run on the same paper_corridor log (mems_2012, K = 2) with

* the filterpy reference backend and the batched numpy backend, and
* the sequential (scalar-by-scalar, the default) and the joint measurement update,

and the Estimates are compared element-wise with ``rtol = 1e-9`` plus an absolute floor for the
elements near zero (y and θ on a straight path, off-diagonal covariances). The floor is
``relative × scale`` with the characteristic magnitude ``SCALE`` of each quantity:

* sequential update on both sides — only scalar divisions, no matrix inverse; round-off is a few
  ulp per update, so ``relative = 1e-12`` (pose: 1e-12 m; measured ≤ 2.3e-15 m beyond rtol);
* the joint update on either side — S⁻¹ amplifies round-off by cond(S); on mems_2012 cond(S) of
  the used rows stays below 1e7 (asserted; worst: direct_filter at 1 Hz, 6.1e6), so
  ε·cond(S) ≈ 1.4e-9 and ``relative = 1e-9`` (pose: 1e-9 m; measured ≤ 3e-11 m beyond rtol).

The last test documents why the sequential form is the default: on the ``ideal`` grade the noise
floors make S of the direct filter nearly singular (cond ≈ 6e13 at 1 Hz), and the joint update's
inverse then costs a few hundredths of a degree of heading, which the sequential form does not.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scheme_support import SCHEMES, make_scheme, simulated

from fusion_arch.angles import wrap_angle
from fusion_arch.estimate import Estimate
from fusion_arch.filters import NumpyBackend, UpdateResult
from fusion_arch.filters.base import MeasurementProblem
from fusion_arch.schemes.base import Scheme
from fusion_arch.truth_sampling import pose_at

FILTERED = [s for s in SCHEMES if make_scheme(s).uses_filter]

#: characteristic magnitude of each compared quantity on paper_corridor (observed maxima: pose
#: 7.2 m and a few mrad, covariance 0.07 m², parameters 0.06, NIS 33)
SCALE = {"pose": 1.0, "pose_covariance": 1e-2, "parameters": 1e-2, "nis": 10.0}
RTOL = 1e-9
SEQUENTIAL_RELATIVE = 1e-12  # scalar updates only: a few ulp of round-off per update
JOINT_RELATIVE = 1e-9  # ε·cond(S) with cond(S) < WELL_CONDITIONED
WELL_CONDITIONED = 1e7
IDEAL_HEADING_LIMIT_DEG = 0.01  # the ideal-sensor contract (test_scheme_contract)


class ConditionRecorder(NumpyBackend):
    """The numpy backend, recording cond(S) of the rows each update actually uses.

    Unused rows (H = 0, placeholder variance) are left out: they are decoupled from the rest
    and would only report the ratio of the placeholder to the real variances.
    """

    def __init__(self) -> None:
        self.conditions: list[float] = []

    def _update(self, problem: MeasurementProblem) -> UpdateResult:
        return self._record(problem, super()._update(problem))

    def _update_sequential(self, problem: MeasurementProblem) -> UpdateResult:
        return self._record(problem, super()._update_sequential(problem))

    def _record(self, problem: MeasurementProblem, result: UpdateResult) -> UpdateResult:
        shape = (problem.runs, problem.measurement_dim, problem.state_dim)
        h = np.broadcast_to(problem.measurement_matrix, shape)
        for run in np.flatnonzero(problem.active):
            used = np.flatnonzero(np.any(h[run] != 0.0, axis=1))
            if used.size:
                s = result.innovation_covariance[run][np.ix_(used, used)]
                self.conditions.append(float(np.linalg.cond(s)))
        return result


def _with_recorder(scheme: Scheme) -> tuple[Scheme, ConditionRecorder]:
    recorder = ConditionRecorder()
    scheme.filter_settings = replace(scheme.filter_settings, backend=recorder)
    return scheme, recorder


def _assert_same_estimate(actual: Estimate, desired: Estimate, relative: float) -> None:
    for key, scale in SCALE.items():
        np.testing.assert_allclose(
            getattr(actual, key),
            getattr(desired, key),
            rtol=RTOL,
            atol=relative * scale,
            err_msg=key,
        )
    np.testing.assert_array_equal(actual.nis_dof, desired.nis_dof)
    np.testing.assert_array_equal(actual.compass_accepted, desired.compass_accepted)


@pytest.fixture(scope="module")
def corridor():
    return simulated("paper_corridor", "mems_2012", 2)


@pytest.mark.parametrize("sequential", [True, False], ids=["sequential", "joint"])
@pytest.mark.parametrize("rate", [10.0, 1.0], ids=["10Hz", "1Hz"])
@pytest.mark.parametrize("name", FILTERED)
def test_filterpy_and_numpy_backends_agree(
    name: str, rate: float, sequential: bool, corridor
) -> None:
    reference = make_scheme(
        name, rate_hz=rate, backend="filterpy", sequential_update=sequential
    ).run(corridor)
    batched = make_scheme(name, rate_hz=rate, backend="numpy", sequential_update=sequential).run(
        corridor
    )
    assert reference.counts["compass_used"] > 0  # the gated compass rows are exercised
    _assert_same_estimate(batched, reference, SEQUENTIAL_RELATIVE if sequential else JOINT_RELATIVE)


@pytest.mark.parametrize(
    "rate",
    [
        pytest.param(100.0, marks=pytest.mark.slow, id="100Hz"),
        pytest.param(10.0, id="10Hz"),
        pytest.param(1.0, id="1Hz"),
    ],
)
@pytest.mark.parametrize("name", FILTERED)
def test_joint_and_sequential_updates_agree_when_well_conditioned(
    name: str, rate: float, corridor
) -> None:
    sequential = make_scheme(name, rate_hz=rate, sequential_update=True).run(corridor)
    scheme, recorder = _with_recorder(make_scheme(name, rate_hz=rate, sequential_update=False))
    joint = scheme.run(corridor)
    assert recorder.conditions and max(recorder.conditions) < WELL_CONDITIONED
    _assert_same_estimate(joint, sequential, JOINT_RELATIVE)


def _heading_error_deg(estimate: Estimate, log) -> np.ndarray:
    truth = pose_at(log.truth, estimate.t)
    return np.degrees(np.abs(wrap_angle(estimate.pose[..., 2] - truth[:, 2])))


def test_an_explicit_inverse_loses_the_heading_where_s_is_near_singular() -> None:
    """Near-singular S (ideal grade, direct_filter, 1 Hz): the explicit inverse loses the
    heading, not the joint update.

    With zero sensor noise the measurement variances sit at the noise floors (1e-12 m²/s² for
    the encoders) while the prior of v, ω is ≈ 0.37 m²/s²: S = H P Hᵀ + R is nearly singular
    (cond ≈ 6e13), so an explicit S⁻¹ carries relative errors ε·cond ≈ 1e-2. filterpy's joint
    update inverts S (``KalmanFilter.update``): heading error 0.033° (measured). The numpy
    backend's joint update solves S against [H P | y] by elimination with partial pivoting
    (``filters.compiled.joint_update``) and keeps the heading to 3.6e-7°, as the sequential
    update does with either backend. Before the elimination the numpy backend inverted S too
    and lost 0.039°, which this test used to assert as the reason for sequential updates.
    """
    log = simulated("paper_corridor", "ideal", 1)
    sequential = make_scheme("direct_filter", sensors="ideal", rate_hz=1.0).run(log)
    scheme, recorder = _with_recorder(
        make_scheme("direct_filter", sensors="ideal", rate_hz=1.0, sequential_update=False)
    )
    joint = scheme.run(log)
    joint_inverse = make_scheme(
        "direct_filter", sensors="ideal", rate_hz=1.0, backend="filterpy", sequential_update=False
    ).run(log)

    assert max(recorder.conditions) > 1e12, f"cond(S) only {max(recorder.conditions):.1e}"
    sequential_error = _heading_error_deg(sequential, log).max()
    joint_error = _heading_error_deg(joint, log).max()
    inverse_error = _heading_error_deg(joint_inverse, log).max()
    assert sequential_error < IDEAL_HEADING_LIMIT_DEG, f"sequential: {sequential_error:.2e} deg"
    assert joint_error < IDEAL_HEADING_LIMIT_DEG, f"joint by elimination: {joint_error:.2e} deg"
    assert inverse_error > IDEAL_HEADING_LIMIT_DEG, f"joint by inverse: only {inverse_error:.2e}"
