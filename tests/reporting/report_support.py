"""Synthetic Hydra sweep folders in the results format (fusion_arch/results.py, fusion_arch/metrics/registry.py).

The final errors are chosen so the winner at each rate is known:

* 1 Hz: indirect_feedback ≈ 0.05 m, direct_filter ≈ 0.20 m (tight spreads: significant);
* 10 Hz: indirect_feedback ≈ 0.10 m, direct_filter ≈ 0.11 m (wide spreads: within the CIs);
* 100 Hz: direct_filter ≈ 0.05 m, indirect_feedback ≈ 0.30 m (significant);
* dead_reckoning 0.50 m at every rate, identical per run (it ignores the filter rate).
"""

from __future__ import annotations

import json
import zlib
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd

from fusion_arch.metrics.registry import PLAUSIBILITY_METRICS
from fusion_arch.nav.parameters import PARAMETER_NAMES

RATES = (1.0, 10.0, 100.0)
SCHEMES = ("dead_reckoning", "direct_filter", "indirect_feedback")
RUNS = 5

#: (scheme, rate) -> (mean, spread) of final_err_m
FINAL_ERROR = {
    ("indirect_feedback", 1.0): (0.05, 0.002),
    ("direct_filter", 1.0): (0.20, 0.002),
    ("indirect_feedback", 10.0): (0.10, 0.05),
    ("direct_filter", 10.0): (0.11, 0.05),
    ("indirect_feedback", 100.0): (0.30, 0.003),
    ("direct_filter", 100.0): (0.05, 0.003),
}
#: the unit pattern added to the means, so the spreads are exact
PATTERN = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])

FIGURE_FILES = (
    "accuracy_vs_rate.png",
    "cost_vs_rate.png",
    "trajectories.png",
    "heading_compass.png",
    "angular_rate.png",
    "parameter_convergence.png",
    "nees.png",
)


def final_errors(scheme: str, rate: float, runs: int = RUNS) -> np.ndarray:
    if scheme == "dead_reckoning":
        return 0.5 + 0.01 * PATTERN[:runs]
    mean, spread = FINAL_ERROR[(scheme, rate)]
    return mean + spread * PATTERN[:runs]


def results_frame(
    scheme: str,
    rate: float,
    *,
    runs: int = RUNS,
    seed: int = 7,
    scenario: str = "paper_corridor",
    gating: str = "field_strength",
    error_scale: float = 1.0,
) -> pd.DataFrame:
    rng = np.random.default_rng(zlib.crc32(repr((scheme, rate, seed, gating)).encode()))
    final = error_scale * final_errors(scheme, rate, runs)
    angle = rng.uniform(-np.pi, np.pi, runs)
    has_filter = scheme != "dead_reckoning"
    frame = pd.DataFrame(
        {
            "scheme": scheme,
            "scenario": scenario,
            "sensors": "mems_2012",
            "gating": gating,
            "filter_rate_hz": float(rate),
            "backend": "numpy",
            "faults": "none",
            "plausibility": "default",
            "seed": seed,
            "run": np.arange(runs),
            "final_err_m": final,
            "final_err_along_m": final * np.cos(angle),
            "final_err_cross_m": final * np.sin(angle),
            "ate_rmse_m": 0.6 * final + rng.uniform(0, 0.01, runs),
            "heading_rmse_deg": rng.uniform(0.5, 2.0, runs),
            "final_heading_err_deg": rng.normal(0, 1, runs),
            "drift_pct": final / 7.0 * 100,
            "rpe_trans_m_per_m": rng.uniform(0.01, 0.05, runs),
            "nees_pose_mean": rng.uniform(2, 4, runs) if has_filter else np.nan,
            "nis_mean": rng.uniform(0.8, 1.2, runs) if has_filter else np.nan,
        }
    )
    for name in PARAMETER_NAMES:
        frame[f"param_err_{name}"] = rng.normal(0, 1e-3, runs) if has_filter else np.nan
    frame["compass_accept_rate"] = rng.uniform(0.3, 0.4, runs) if has_filter else np.nan
    frame["compass_precision"] = rng.uniform(0.9, 1.0, runs) if has_filter else np.nan
    frame["compass_recall"] = rng.uniform(0.5, 0.6, runs) if has_filter else np.nan
    for metric in PLAUSIBILITY_METRICS:  # one column per stream the project declares
        frame[metric.name] = np.zeros(runs, dtype=np.int64)
    frame["diverged"] = False
    frame["diverged_reason"] = ""
    frame["parameter_bound_hits"] = np.zeros(runs, dtype=np.int64)
    frame["cpu_s_per_sim_s"] = (1e-4 if not has_filter else 1e-3 * rate) * (1 + seed / 100)
    frame["batch_cpu_s_per_sim_s"] = frame["cpu_s_per_sim_s"] / 10
    frame["flops_per_sim_s"] = 1e4 if not has_filter else 2e5 * rate
    return frame


def series_arrays(scheme: str, rate: float, runs: int = RUNS) -> dict[str, np.ndarray]:
    truth_t = np.linspace(0.0, 10.0, 21)
    truth_pose = np.stack([0.7 * truth_t, np.zeros_like(truth_t), np.zeros_like(truth_t)], 1)
    est_t = np.linspace(0.05, 10.0, 50)
    drift = final_errors(scheme, rate, runs)[0] * est_t / est_t[-1]
    est_pose = np.stack([0.7 * est_t, drift, 0.01 * np.sin(est_t)], 1)
    has_filter = scheme != "dead_reckoning"
    updates = int(10 * min(rate, 5.0)) if has_filter else 0
    update_t = np.linspace(0.1, 10.0, updates)
    compass_t = np.linspace(0.0, 10.0, 11)
    param_mean = np.outer(np.exp(-update_t), np.linspace(1e-3, 1e-2, len(PARAMETER_NAMES)))
    param_mean[:, 5] = np.nan  # s_acc_x: a parameter the truth does not hold
    return {
        "truth_t": truth_t,
        "truth_pose": truth_pose,
        "est_t": est_t,
        "est_pose": est_pose,
        "dr_pose": np.stack([0.7 * est_t, -0.05 * est_t, -0.005 * est_t], 1),
        "nav_t": est_t.copy(),
        "heading_encoder": -0.01 * est_t,
        "heading_gyro": 0.005 * est_t,
        "rate_encoder": np.full(est_t.size, -0.01),
        "rate_gyro": np.full(est_t.size, 0.005),
        "compass_t": compass_t,
        "compass_heading": 0.02 * np.cos(compass_t),
        "compass_accepted": (np.arange(compass_t.size) % 3 != 0).astype(float),
        "field_strength_T": 50e-6 - 5e-6 * np.sin(compass_t),
        "update_t": update_t,
        "nees_mean": 3.0 + 0.5 * np.sin(update_t) if has_filter else np.zeros(0),
        "nees_runs": np.array(float(runs)),
        "param_mean": param_mean,
        "param_std_runs": 0.3 * np.abs(param_mean),
    }


def meta(scheme: str, rate: float, runs: int = RUNS) -> dict:
    return {
        "config": {"scheme": {"name": scheme}, "filter": {"rate_hz": rate}, "mc": {"runs": runs}},
        "versions": {"python": "3.11.7", "numpy": np.__version__, "fusion_arch": "0.1.0"},
        "git_revision": "0123456789abcdef0123456789abcdef01234567",
        "timings": {"simulate_s": 0.1, "estimate_s": 0.2, "metrics_s": 0.05, "total_s": 0.4},
        "created_utc": "2026-12-12T10:00:00+00:00",
        "runs": runs,
        "schema": "fusion_arch.results/2",
    }


def write_job(
    folder: Path,
    scheme: str,
    rate: float,
    *,
    series: bool = True,
    runs: int = RUNS,
    **frame_options: object,
) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    results_frame(scheme, rate, runs=runs, **frame_options).to_parquet(folder / "results.parquet")
    (folder / "meta.json").write_text(json.dumps(meta(scheme, rate, runs)))
    if series:
        np.savez(folder / "series.npz", **series_arrays(scheme, rate, runs))


def write_sweep(
    root: Path,
    *,
    schemes: Iterable[str] = SCHEMES,
    rates: Iterable[float] = RATES,
    without_series: Iterable[int] = (),
    **frame_options: object,
) -> list[tuple[str, float]]:
    """A sweep folder like Hydra's: 0/, 1/, … plus .hydra/, multirun.yaml and a failed job."""
    skip = set(without_series)
    jobs = [(s, r) for s in schemes for r in rates]
    for number, (scheme, rate) in enumerate(jobs):
        write_job(root / str(number), scheme, rate, series=number not in skip, **frame_options)
    (root / ".hydra").mkdir(parents=True, exist_ok=True)
    (root / ".hydra" / "config.yaml").write_text("task: compare\n")
    (root / str(len(jobs))).mkdir()  # a job that failed before writing anything
    (root / "multirun.yaml").write_text(
        "hydra:\n  overrides:\n    task:\n    - scheme=dead_reckoning,direct_filter,indirect_feedback\n"
        "    - filter.rate_hz=1,10,100\n"
    )
    return jobs
