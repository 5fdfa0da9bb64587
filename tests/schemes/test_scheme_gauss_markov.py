"""Gauss–Markov parameters (``Tuning.parameter_correlation_time_s``): the decay step of the one
filtering loop, checked against its two limits in every scheme that holds the parameter."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from omegaconf import OmegaConf
from scheme_support import CONF, FILTERED, component, simulated

from fusion_arch.experiment import instantiate_scheme
from fusion_arch.nav.parameters import PARAMETER_NAMES
from fusion_arch.schemes.base import FilterSettings
from fusion_arch.tuning import Tuning, matched_tuning

B_COMPASS = PARAMETER_NAMES.index("b_compass")


def _tuning(q: float, correlation_s: float | None) -> Tuning:
    base = matched_tuning(component("sensors", "mems_2012"))
    walk = {**base.parameter_random_walk, "b_compass": q}
    correlation = {} if correlation_s is None else {"b_compass": correlation_s}
    return replace(base, parameter_random_walk=walk, parameter_correlation_time_s=correlation)


def _run(name: str, tuning: Tuning, log):
    scheme = instantiate_scheme(
        OmegaConf.load(CONF / "scheme" / f"{name}.yaml"),
        FilterSettings.from_config(10.0, "numpy", True),
        component("gating", "chi2"),
        component("sensors", "mems_2012"),
        tuning,
    )
    return scheme.run(log)


def _holds_b_compass(name: str) -> bool:
    layout = _run_layout(name)
    return layout.has("b_compass") or layout.has("db_compass")


def _run_layout(name: str):
    from scheme_support import make_scheme

    return make_scheme(name).description().state


COMPASS_SCHEMES = [s for s in FILTERED if _holds_b_compass(s)]


def test_every_compass_scheme_holds_the_compass_bias() -> None:
    assert {"indirect_feedback", "direct_filter", "direct_prefilter"} <= set(COMPASS_SCHEMES)


@pytest.mark.parametrize("name", COMPASS_SCHEMES)
def test_a_very_long_correlation_time_is_the_random_walk(name: str) -> None:
    """T ≫ the log: e^(−Δ/T) → 1 and q²·T/2·(1 − e^(−2Δ/T)) → q²·Δ, the random walk's."""
    log = simulated("umbmark_ccw", "mems_2012", 2)
    walk = _run(name, _tuning(2e-3, None), log)
    markov = _run(name, _tuning(2e-3, 1e12), log)
    np.testing.assert_allclose(markov.pose, walk.pose, rtol=0, atol=1e-9)
    np.testing.assert_allclose(markov.parameter_std, walk.parameter_std, rtol=1e-7, atol=1e-12)


@pytest.mark.parametrize("name", COMPASS_SCHEMES)
def test_an_unobserved_gauss_markov_parameter_reverts_to_its_prior_and_stationary_std(
    name: str,
) -> None:
    """Without compass readings nothing observes b_compass: its estimate stays at the prior mean
    and its std goes from the prior's to the stationary q·√(T/2) within a few T."""
    log = simulated("umbmark_ccw", "mems_2012", 2)
    log = replace(log, streams={k: v for k, v in log.streams.items() if k != "compass"})
    q, correlation_s = 0.02, 4.0
    estimate = _run(name, _tuning(q, correlation_s), log)
    prior = matched_tuning(component("sensors", "mems_2012")).priors["b_compass"]
    assert prior.std != pytest.approx(q * np.sqrt(correlation_s / 2), rel=0.1)
    np.testing.assert_allclose(estimate.parameters[:, -1, B_COMPASS], prior.mean, atol=1e-12)
    np.testing.assert_allclose(
        estimate.parameter_std[:, -1, B_COMPASS], q * np.sqrt(correlation_s / 2), rtol=1e-6
    )
