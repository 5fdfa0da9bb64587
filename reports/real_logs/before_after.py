"""Before (tuning=matched) / after (tuning=identified) table of experiment=real_logs.

    python reports/real_logs/before_after.py MATCHED_SWEEP IDENTIFIED_SWEEP > reports/real_logs/before_after.md

Reads each job's results.parquet and meta.json (its final_pose). Jackal: the distance of the
final position to robot_localization's EKF on the same bag, (1.021, 3.429) m — their regression
value (robot_localization test/test_ekf_localization_node_bag2), not ground truth. libRSF: ATE
against its ground truth and the dead-reckoning ATE of the same tuning.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pandas as pd

ROBOT_LOCALIZATION_FINAL_M = (1.021, 3.429)
FILTERING = (
    "direct_prefilter",
    "direct_filter",
    "indirect_feedback",
    "indirect_feedforward",
    "invariant_ekf",
)


def jobs(sweep: Path) -> pd.DataFrame:
    rows = []
    for meta_path in sorted(sweep.glob("*/meta.json")):
        meta = json.loads(meta_path.read_text())
        table = pd.read_parquet(meta_path.parent / "results.parquet")
        row = table.iloc[0].to_dict()
        x, y, _ = meta.get("final_pose", [[math.nan] * 3])[0]
        row.update(final_x_m=x, final_y_m=y)
        rows.append(row)
    return pd.DataFrame(rows)


def main(matched: Path, identified: Path) -> None:
    before, after = jobs(matched), jobs(identified)
    keys = ["scenario", "scheme", "filter_rate_hz"]
    both = before.merge(after, on=keys, suffixes=("_before", "_after"))
    rx, ry = ROBOT_LOCALIZATION_FINAL_M
    print("# experiment=real_logs: tuning=matched (before) vs tuning=identified (after)\n")
    print(f"Sweeps: `{matched}` (matched), `{identified}` (identified).\n")
    jackal = both[both.scenario == "jackal_test2"].sort_values(["filter_rate_hz", "scheme"])
    print("## jackal_test2: final position vs robot_localization's (1.021, 3.429) m\n")
    print(
        "Both sweeps start at the heading of the IMU's first orientation, the frame"
        " robot_localization's EKF starts in (its test fuses that yaw;"
        " `dataset.initial_heading_from_imu_orientation`).\n"
    )
    print(
        "| scheme | rate [Hz] | before: final (x, y) [m] | before: distance [m] | diverged |"
        " after: final (x, y) [m] | after: distance [m] | diverged | within 2 m |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for _, r in jackal.iterrows():
        cells = []
        for side in ("before", "after"):
            x, y = r[f"final_x_m_{side}"], r[f"final_y_m_{side}"]
            d = math.hypot(x - rx, y - ry)
            flag = r[f"diverged_{side}"]
            reason = r[f"diverged_reason_{side}"]
            cells += [f"({x:.2f}, {y:.2f})", f"{d:.2f}", f"{'yes: ' + reason if flag else 'no'}"]
        d_after = math.hypot(r["final_x_m_after"] - rx, r["final_y_m_after"] - ry)
        ok = (
            "—"
            if r.scheme not in FILTERING
            else ("yes" if d_after <= 2.0 and not r["diverged_after"] else "**no**")
        )
        print(f"| {r.scheme} | {r.filter_rate_hz:g} | " + " | ".join(cells) + f" | {ok} |")
    librsf = both[both.scenario == "librsf_indoor_uwb"].sort_values(["filter_rate_hz", "scheme"])
    print(
        "\n## librsf_indoor_uwb: ATE against its ground truth (metrics.align=auto: none, the reference"
        " is in the log's odometry frame)\n"
    )
    print("| scheme | rate [Hz] | before: ATE [m] | after: ATE [m] | after ≤ dead reckoning's |")
    print("| --- | --- | --- | --- | --- |")
    for rate, group in librsf.groupby("filter_rate_hz"):
        dr = group[group.scheme == "dead_reckoning"]["ate_rmse_m_after"].iloc[0]
        for _, r in group.iterrows():
            ok = "yes" if r["ate_rmse_m_after"] <= dr + 1e-12 else "**no**"
            print(
                f"| {r.scheme} | {rate:g} | {r['ate_rmse_m_before']:.3f} |"
                f" {r['ate_rmse_m_after']:.3f} | {ok} |"
            )


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
