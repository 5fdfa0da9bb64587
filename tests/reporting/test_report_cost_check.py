"""The flop model checked against measured CPU time: a constant cost per flop fitted robustly,
configurations beyond ×2 named, in the findings and in the cost figure."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from fusion_arch.reporting.cost_check import cost_check, cpu_column
from fusion_arch.reporting.findings import _cost_sentence


def _summary(cpu_scale: dict[str, float]) -> pd.DataFrame:
    rows = []
    for scheme, scale in cpu_scale.items():
        for rate in (1.0, 10.0, 100.0):
            flops = 1e5 * rate
            rows.append(
                {
                    "scheme": scheme,
                    "filter_rate_hz": rate,
                    "flops_per_sim_s_mean": flops,
                    "cpu_s_per_sim_s_mean": np.nan,  # batched jobs only
                    "batch_cpu_s_per_sim_s_mean": scale * 3e-9 * flops,
                }
            )
    return pd.DataFrame(rows)


def test_the_constant_is_the_median_and_outliers_are_named() -> None:
    summary = _summary({"a": 1.0, "b": 1.0, "c": 1.2, "slow": 5.0})
    check = cost_check(summary)
    assert check is not None and check.cpu == "batch_cpu_s_per_sim_s"
    # the median of the twelve log ratios lies between the sixth (1) and seventh (1.2)
    assert check.seconds_per_flop == pytest.approx(3e-9 * np.sqrt(1.2))
    assert set(check.disagreeing["scheme"]) == {"slow"}
    text = _cost_sentence(summary)
    assert "within ×2 of the measured time for 9 of them" in text
    assert "slow at 1 Hz, 10 Hz, 100 Hz (measured ×4.56 the model)" in text
    assert "interpreter overhead" in text and "below the model" not in text


def test_agreement_is_said_and_single_run_times_are_preferred() -> None:
    summary = _summary({"a": 1.0, "b": 1.5})
    summary["cpu_s_per_sim_s_mean"] = summary["batch_cpu_s_per_sim_s_mean"]
    assert cpu_column(summary) == "cpu_s_per_sim_s"
    text = _cost_sentence(summary)
    assert text.endswith("for 6 of them.") and "disagrees" not in text


def test_no_flops_no_check() -> None:
    summary = _summary({"a": 1.0})
    summary["flops_per_sim_s_mean"] = np.nan
    assert cost_check(summary) is None and _cost_sentence(summary) is None
