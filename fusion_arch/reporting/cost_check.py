"""The flop model checked against measured CPU time (issue 12, item 5).

The analytic model (:mod:`fusion_arch.metrics.cost`) counts the floating-point operations of each
scheme per simulated second; the jobs measure the scheme's process time per simulated second
(``cpu_s_per_sim_s`` for single-run jobs, else ``batch_cpu_s_per_sim_s`` per run). If the model
described the cost, CPU time would be a constant times the flop count. The constant is estimated
robustly as the median of CPU time / flops over every configuration (scheme × rate) with both
figures, and a configuration *disagrees* with the model when its measured time is more than
:data:`DISAGREEMENT_FACTOR` times, or less than 1/:data:`DISAGREEMENT_FACTOR` of, the constant
times its flops — typically where per-step interpreter overhead, which no flop count sees,
dominates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

#: measured / modelled beyond this factor (either way) is a disagreement
DISAGREEMENT_FACTOR = 2.0


def cpu_column(summary: pd.DataFrame) -> str:
    """``cpu_s_per_sim_s`` where single-run jobs measured it, else ``batch_cpu_s_per_sim_s``."""
    single = summary.get("cpu_s_per_sim_s_mean")
    if single is not None and np.isfinite(single.to_numpy(dtype=float)).any():
        return "cpu_s_per_sim_s"
    return "batch_cpu_s_per_sim_s"


@dataclass(frozen=True)
class CostCheck:
    """``rows``: scheme, filter_rate_hz, flops, cpu_s (per simulated second), ratio (measured /
    model); ``seconds_per_flop``: the fitted constant [s]; ``cpu``: the CPU column used."""

    rows: pd.DataFrame
    seconds_per_flop: float
    cpu: str

    @property
    def disagreeing(self) -> pd.DataFrame:
        r = self.rows["ratio"]
        return self.rows[(r > DISAGREEMENT_FACTOR) | (r < 1.0 / DISAGREEMENT_FACTOR)]


def cost_check(summary: pd.DataFrame) -> CostCheck | None:
    """The check over the summary rows of one study, or None without two comparable rows."""
    cpu = cpu_column(summary)
    if f"{cpu}_mean" not in summary or "flops_per_sim_s_mean" not in summary:
        return None
    flops = summary["flops_per_sim_s_mean"].to_numpy(dtype=float)
    seconds = summary[f"{cpu}_mean"].to_numpy(dtype=float)
    ok = np.isfinite(flops) & np.isfinite(seconds) & (flops > 0) & (seconds > 0)
    if ok.sum() < 2:
        return None
    rows = pd.DataFrame(
        {
            "scheme": summary["scheme"].to_numpy()[ok],
            "filter_rate_hz": summary["filter_rate_hz"].to_numpy(dtype=float)[ok],
            "flops": flops[ok],
            "cpu_s": seconds[ok],
        }
    )
    per_flop = float(np.exp(np.median(np.log(rows["cpu_s"] / rows["flops"]))))
    rows["ratio"] = rows["cpu_s"] / (per_flop * rows["flops"])
    return CostCheck(rows.reset_index(drop=True), per_flop, cpu)
