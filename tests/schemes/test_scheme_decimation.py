"""Output decimation (``filter.record_every``): the kept samples equal the full run's."""

from __future__ import annotations

import numpy as np
import pytest
from scheme_support import FILTERED, make_scheme, simulated

from fusion_arch.schemes.base import Decimation, FilteringScheme, FilterSettings, SchemeError


def _kept(size: int, every: int) -> np.ndarray:
    kept = list(range(0, size, every))
    if kept[-1] != size - 1:
        kept.append(size - 1)
    return np.array(kept)


def test_decimation_keeps_every_nth_and_the_last() -> None:
    assert Decimation(10, 3).kept.tolist() == [0, 3, 6, 9]
    assert Decimation(11, 3).kept.tolist() == [0, 3, 6, 9, 10]
    assert Decimation(11, 3).position.tolist() == [0, -1, -1, 1, -1, -1, 2, -1, -1, 3, 4]


@pytest.mark.parametrize("every", [0, -2, 1.5, True])
def test_record_every_must_be_a_whole_number(every) -> None:
    with pytest.raises(SchemeError, match="record_every"):
        FilterSettings.from_config(10.0, record_every=every)


@pytest.mark.parametrize("name", FILTERED)
def test_decimated_estimate_equals_the_kept_samples_of_the_full_one(name: str) -> None:
    scheme = make_scheme(name)
    assert isinstance(scheme, FilteringScheme)
    log = simulated("paper_corridor", "mems_2012", 2)
    full = make_scheme(name).run(log)
    scheme.filter_settings = FilterSettings.from_config(10.0, record_every=7)
    part = scheme.run(log)
    part.validate()
    steps, updates = _kept(full.t.size, 7), _kept(full.update_t.size, 7)
    assert np.array_equal(part.t, full.t[steps])
    assert np.array_equal(part.pose, full.pose[:, steps])
    assert np.array_equal(part.degraded, full.degraded[:, steps])
    assert np.array_equal(part.update_t, full.update_t[updates])
    for field in ("pose_covariance", "parameters", "parameter_std", "nis", "nis_dof"):
        assert np.array_equal(
            getattr(part, field), getattr(full, field)[:, updates], equal_nan=True
        ), field
    assert part.counts == full.counts
