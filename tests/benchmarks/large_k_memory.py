"""Measured script (too long for CI): 1000 Monte Carlo runs in bounded memory.

    python tests/benchmarks/large_k_memory.py OUT_DIR [--runs 1000] [--budget-gb 2] [--parts all]

1. One job, ``fusion-arch scenario=waypoint_tour filter.rate_hz=100 mc.runs=1000
   job.memory_budget_gb=2``, its resident memory sampled every 0.1 s from /proc (the peak is
   reported; the limit of the issue is 2.5 GB).
2. Ten jobs of 100 runs (``mc.first_run=0,100,…,900``), whose rows must equal the 1000-run job's
   row for row (every column but the measured CPU times). ``--parts 0,9`` runs only some of them.

Writes OUT_DIR/summary.json and prints it. Runs one BLAS thread per job (``job.threads=1``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd

COMMON = ["filter.rate_hz=100", "job.threads=1"]
TIMING = ["cpu_s_per_sim_s", "batch_cpu_s_per_sim_s"]


def _rss_kib(pid: int) -> int:
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return 0
    for line in text.splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


def run_job(overrides: list[str], out: Path) -> dict:
    """Run one fusion-arch job, sampling its RSS; return wall time, peak RSS and exit status."""
    command = [sys.executable, "-m", "fusion_arch", *COMMON, *overrides]
    overrides = [*overrides]
    command += [f"output.dir={out}", f"hydra.run.dir={out / 'hydra'}"]
    started = time.perf_counter()
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    peak = [0]

    def sample() -> None:
        while proc.poll() is None:
            peak[0] = max(peak[0], _rss_kib(proc.pid))
            time.sleep(0.1)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    _, stderr = proc.communicate()
    sampler.join()
    return {
        "command": " ".join(["fusion-arch", *COMMON, *overrides]),
        "returncode": proc.returncode,
        "wall_s": round(time.perf_counter() - started, 1),
        "peak_rss_gb": round(peak[0] * 1024 / 1e9, 3),
        "stderr_tail": stderr.strip().splitlines()[-3:],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--budget-gb", type=float, default=2.0)
    parser.add_argument("--parts", default="all", help="'all', 'none' or e.g. '0,9'")
    parser.add_argument("--scenario", default="waypoint_tour")
    args = parser.parse_args()
    COMMON.insert(0, f"scenario={args.scenario}")
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    summary: dict = {"runs": args.runs, "budget_gb": args.budget_gb}
    big = out / f"k{args.runs}"
    if not (big / "meta.json").is_file():
        summary["big"] = run_job(
            [f"mc.runs={args.runs}", f"job.memory_budget_gb={args.budget_gb}"], big
        )
    meta = json.loads((big / "meta.json").read_text())
    summary["big_memory"] = meta["memory"]
    summary["big_timings"] = meta["timings"]
    whole = pd.read_parquet(big / "results.parquet").drop(columns=TIMING)
    step = args.runs // 10
    parts = (
        range(10)
        if args.parts == "all"
        else []
        if args.parts == "none"
        else [int(p) for p in args.parts.split(",")]
    )
    compared = []
    for part in parts:
        folder = out / f"part{part}"
        if not (folder / "meta.json").is_file():
            summary[f"part{part}"] = run_job(
                [f"mc.runs={step}", f"mc.first_run={part * step}"], folder
            )
        rows = pd.read_parquet(folder / "results.parquet").drop(columns=TIMING)
        expected = whole[whole["run"].between(part * step, (part + 1) * step - 1)]
        pd.testing.assert_frame_equal(rows.reset_index(drop=True), expected.reset_index(drop=True))
        compared.append(part)
        summary["equal_parts"] = compared
        (out / "summary.json").write_text(json.dumps(summary, indent=2))
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    os.environ.setdefault("CI", "1")
    main()
