"""Pieces of the one filtering loop (fusion_arch/schemes/base.py) on their compiled routes."""

from __future__ import annotations

import numpy as np
import pytest

from fusion_arch.paths import config_dir
from fusion_arch.schemes.base import Belief, _finite_belief


def test_compiled_health_check_equals_the_numpy_expression() -> None:
    """A run is healthy when its mean is finite and its variances finite and ≥ −1e-12: NaN and
    infinite means and variances, a slightly and a clearly negative variance, and an off-diagonal
    NaN (not a variance: healthy)."""
    rng = np.random.default_rng(4)
    runs, n = 9, 6
    mean = rng.standard_normal((runs, n))
    covariance = np.repeat(np.eye(n)[None], runs, axis=0)
    mean[1, 2] = np.nan
    mean[2, 0] = np.inf
    covariance[3, 4, 4] = np.nan
    covariance[4, 1, 1] = -np.inf
    covariance[5, 3, 3] = -1e-13  # round-off: healthy
    covariance[6, 3, 3] = -1e-9
    covariance[7, 0, 1] = np.nan  # off the diagonal
    belief = Belief(mean=mean, covariance=covariance)
    want = _finite_belief(belief, compiled=False)
    np.testing.assert_array_equal(_finite_belief(belief), want)
    np.testing.assert_array_equal(want, [1, 0, 0, 0, 0, 1, 0, 1, 1])


def _compiled_signatures() -> dict[str, int]:
    """Specialisations compiled (or loaded) so far of every kernel of the compiled modules."""
    import numba

    import fusion_arch.filters.compiled as filters_compiled
    import fusion_arch.nav.compiled as nav_compiled

    return {
        f"{module.__name__}.{name}": len(getattr(module, name).signatures)
        for module in (nav_compiled, filters_compiled)
        for name in dir(module)
        if isinstance(getattr(module, name), numba.core.registry.CPUDispatcher)
    }


@pytest.mark.parametrize("backend", ["numpy", "filterpy"])
def test_prepare_loads_every_kernel_a_run_uses(backend: str) -> None:
    """After ``Scheme.prepare`` no run loads or compiles a kernel inside its timing: every
    scheme on a log with a compass and a magnetometer adds no specialisation (before this test,
    six model kernels and one variant of another were loaded inside the first timed run)."""
    from fusion_arch.bench import make_scheme, simulated_log

    log = simulated_log("paper_corridor", 2)
    names = sorted(path.stem for path in (config_dir() / "scheme").glob("*.yaml"))
    schemes = [make_scheme(name, 10.0, backend) for name in names]
    for scheme in schemes:
        scheme.prepare()
    before = _compiled_signatures()
    for scheme in schemes:
        scheme.run(log)
    after = _compiled_signatures()
    assert {k: (before[k], v) for k, v in after.items() if v != before[k]} == {}
