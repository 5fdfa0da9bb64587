"""Right-invariant EKF: its coordinate change, the log-linear property, the retraction, and that
it estimates as well as the additive feedback filter it is a change of coordinates of."""

from __future__ import annotations

import numpy as np
import pytest
from scheme_support import component, make_scheme, simulated

from fusion_arch.models.error_state import ErrorStateTransition
from fusion_arch.nav import initial_state, preintegrate, propagate
from fusion_arch.nav.error_model import ErrorStateNoise
from fusion_arch.schemes.base import Belief
from fusion_arch.schemes.invariant_ekf import (
    InvariantEKF,
    invariant_transform,
    retract,
    se2_left_jacobian,
    transform_column,
    transform_left,
    transform_right_inverse,
    transform_right_transpose,
)
from fusion_arch.truth_sampling import pose_at


def _far_block():
    """A block of real readings navigated from far off the origin, moving and turning."""
    log = simulated("umbmark_ccw", "mems_2012", 1)
    inputs = preintegrate(log)
    speed = 0.5 * (inputs.encoder_left + inputs.encoder_right)[0]
    start = int(np.argmax(np.convolve(np.abs(speed), np.ones(100), "valid")))  # moving most
    block = inputs.block(start, start + 100)
    state = initial_state(np.array([30.0, 20.0, 0.5]), 1)
    state[:, 3:] = [0.2, 0.1]
    return propagate(state, block, np.zeros((1, 10)), inputs.nominal_track_width_m), inputs


def test_transform_and_its_inverse() -> None:
    state = np.array([[1.0, 2.0, 0.3, 0.25, -0.1]])
    t, t_inv = invariant_transform(state), invariant_transform(state, inverse=True)
    np.testing.assert_allclose(t[0] @ t_inv[0], np.eye(t.shape[-1]), atol=1e-15)
    assert t[0, 0, 2] == 2.0 and t[0, 1, 2] == -1.0  # ζ_p = δp − δθ J p̂


def test_structured_products_equal_the_dense_ones() -> None:
    """T M, T⁻¹ M, M T⁻¹ and M Tᵀ with T = I + c e_θᵀ, as the scheme forms them, against the
    dense (K, n, n) products."""
    rng = np.random.default_rng(5)
    states = rng.normal(0.0, 30.0, (4, 5))
    c = transform_column(states)
    t, t_inv = invariant_transform(states), invariant_transform(states, inverse=True)
    n = t.shape[-1]
    m = rng.normal(size=(4, n, n))
    rows = rng.normal(size=(4, 3, n))
    for got, want in (
        (transform_left(c, m), t @ m),
        (transform_left(c, m, inverse=True), t_inv @ m),
        (transform_right_inverse(m, c), m @ t_inv),
        (transform_right_inverse(rows, c), rows @ t_inv),
        (transform_right_transpose(m, c), m @ np.swapaxes(t, 1, 2)),
    ):
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-12)
    # the reported additive pose covariance T⁻¹ P T⁻ᵀ (pose block) at the corrected state
    scheme = object.__new__(InvariantEKF)
    belief = Belief(mean=np.zeros((4, n)), covariance=m @ np.swapaxes(m, 1, 2))
    belief.extra["transform_column"] = c
    dense = t_inv @ belief.covariance @ np.swapaxes(t_inv, 1, 2)
    np.testing.assert_allclose(
        scheme.output_pose_covariance(belief), dense[:, :3, :3], rtol=1e-13, atol=1e-12
    )


def test_pose_block_of_the_invariant_transition_is_the_identity() -> None:
    """The log-linear property: for body-frame inputs the right-invariant pose error does not
    move, whatever the trajectory (Barrau & Bonnabel 2017); the additive one does."""
    trajectory, _ = _far_block()
    phi, _ = ErrorStateTransition(ErrorStateNoise()).block(trajectory)
    t_end = invariant_transform(trajectory.final_state)
    t_start_inverse = invariant_transform(trajectory.initial_state, inverse=True)
    invariant = (t_end @ phi @ t_start_inverse)[0, :3, :3]
    np.testing.assert_allclose(invariant, np.eye(3), atol=1e-12)
    assert np.abs(phi[0, :2, 2]).max() > 0.1  # additive: a heading error moves the position


def test_retraction_is_the_se2_exponential() -> None:
    state = np.array([[3.0, -2.0, 0.4, 0.3, 0.1]])
    n = invariant_transform(state).shape[-1]
    zero = retract(state, np.zeros((1, n)))
    np.testing.assert_allclose(zero, state, atol=1e-15)
    zeta = np.zeros((1, n))
    zeta[0, 2] = np.pi / 2  # a pure rotation about the world origin
    turned = retract(state, zeta)
    np.testing.assert_allclose(turned[0, :2], [2.0, 3.0], atol=1e-12)
    np.testing.assert_allclose(turned[0, 3:], [-0.1, 0.3], atol=1e-12)
    small = np.zeros((1, n))
    small[0, :5] = [1e-6, -2e-6, 3e-6, 1e-6, 2e-6]
    delta = np.einsum("kij,kj->ki", invariant_transform(state, inverse=True), small)
    np.testing.assert_allclose(retract(state, small) - state, delta[:, :5], atol=1e-11)
    np.testing.assert_allclose(se2_left_jacobian(np.array([1e-9]))[0], np.eye(2), atol=1e-9)


@pytest.mark.slow
def test_invariant_and_additive_feedback_agree_with_position_fixes_far_from_the_origin() -> None:
    """Both are first-order equivalent; with UWB fixes on the 345 s waypoint tour the invariant
    filter must stay consistent (its NIS per dof near 1) and as accurate as the additive one."""
    from hydra.utils import instantiate
    from omegaconf import OmegaConf

    from fusion_arch.experiment import instantiate_scheme
    from fusion_arch.paths import config_dir
    from fusion_arch.schemes.base import FilterSettings
    from fusion_arch.simulation import simulate

    cfg = OmegaConf.load(config_dir() / "sensors" / "mems_2012.yaml")
    cfg.position_fix = OmegaConf.load(config_dir() / "sensors" / "position_fix" / "uwb.yaml")
    sensors = instantiate(cfg)
    log = simulate(component("scenario", "waypoint_tour"), sensors, runs=2, seed=3)
    ate = {}
    for name in ("indirect_feedback", "invariant_ekf"):
        scheme = instantiate_scheme(
            OmegaConf.load(config_dir() / "scheme" / f"{name}.yaml"),
            FilterSettings.from_config(10.0),
            component("gating", "field_strength"),
            sensors,
        )
        est = scheme.run(log)
        truth = pose_at(log.truth, est.t)
        ate[name] = np.sqrt(np.mean(np.sum((est.pose[..., :2] - truth[None, :, :2]) ** 2, -1)))
        nis = np.nanmean(est.nis / np.maximum(est.nis_dof, 1))
        assert 0.7 < nis < 1.3, f"{name}: NIS per dof {nis:.2f}"
    assert ate["invariant_ekf"] < 1.2 * ate["indirect_feedback"], ate


def test_invariant_ekf_declares_itself_an_indirect_scheme() -> None:
    d = make_scheme("invariant_ekf").description()
    feedback = make_scheme("indirect_feedback").description()
    assert d.kind == "indirect" and d.state == feedback.state and not d.propagates_error_mean


def test_compiled_retraction_equals_the_numpy_route() -> None:
    """Random states and corrections: small angles (the series branch), large ones, and a
    heading that wraps across ±π."""
    rng = np.random.default_rng(21)
    k = 8
    state = rng.uniform(-3.0, 3.0, (k, 5))
    state[0, 2] = np.pi - 1e-3
    zeta = rng.normal(0.0, 0.3, (k, 19))
    zeta[0, 2] = 0.01  # wraps past π
    zeta[1, 2] = 3e-7  # series branch
    zeta[2, 2] = 0.0
    want = retract(state, zeta, compiled=False)
    np.testing.assert_allclose(retract(state, zeta), want, rtol=1e-14, atol=1e-14)
    assert want[0, 2] < 0  # wrapped
