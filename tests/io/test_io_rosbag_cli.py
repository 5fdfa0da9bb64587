"""A bag never seen before, from the command line alone: dataset=rosbag with every field set.

The synthetic bag (bag_support.py: IMU mounted upside down and turned, NavSatFix track, no
magnetometer) is estimated by the paper's scheme, scored against its GPS after SE(2) alignment,
and exported as TUM files that evo scores to the same ATE.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from bag_support import FIX, IMU, ODOM, write_synthetic_bag
from cli_support import fusion_arch
from evo.core import metrics as evo_metrics
from evo.core import sync
from evo.tools import file_interface

BAG_ARGS = (
    "dataset=rosbag",
    "dataset.path=synthetic.bag",  # relative to where the user stands
    f"dataset.odometry_topic={ODOM}",
    f"dataset.imu_topic={IMU}",
    f"dataset.navsat_topic={FIX}",
    "dataset.compass_from_imu_orientation=true",
    "dataset.imu_mount_yaw_pitch_roll_deg=[90,0,180]",
    "dataset.track_width_m=0.5",
)


def test_unseen_bag_runs_from_the_command_line_scored_against_its_gps(tmp_path: Path) -> None:
    write_synthetic_bag(tmp_path)
    done = fusion_arch(
        *BAG_ARGS,
        "scheme=indirect_feedback",
        "gating=none",  # no magnetometer: the field-strength gate cannot run
        "metrics.align=se2",
        "output.trajectories=tum",
        "hydra.run.dir=job",
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    assert "ATE" in done.stdout and "(se2-aligned)" in done.stdout
    job = tmp_path / "job"
    table = pd.read_parquet(job / "results.parquet")
    assert table["scenario"].tolist() == ["rosbag"] and not table["diverged"].any()
    ate = float(table["ate_rmse_m"].iloc[0])
    # noise-free sensors and a correct mount: the fused track lies on the GPS track
    assert ate < 0.02, ate
    alignment = json.loads((job / "meta.json").read_text())["alignment"]
    assert alignment["method"] == "se2" and alignment["reference_frame"] == "external"
    assert alignment["runs"][0]["pairs"] == 98
    folder = job / "trajectories"
    assert sorted(p.name for p in folder.iterdir()) == [
        "reference.tum",
        "run_0000_estimate.tum",
        "run_0000_estimate_at_reference.tum",
    ]
    # evo_ape tum reference.tum run_0000_estimate_at_reference.tum --align, through evo's API
    reference = file_interface.read_tum_trajectory_file(folder / "reference.tum")
    estimate = file_interface.read_tum_trajectory_file(
        folder / "run_0000_estimate_at_reference.tum"
    )
    reference, estimate = sync.associate_trajectories(reference, estimate)
    estimate.align(reference)
    ape = evo_metrics.APE(evo_metrics.PoseRelation.translation_part)
    ape.process_data((reference, estimate))
    np.testing.assert_allclose(ape.get_statistic(evo_metrics.StatisticsType.rmse), ate, rtol=1e-5)
    with np.load(job / "series.npz") as series:
        assert str(series["alignment_method"]) == "se2" and series["ref_error_m"].size == 98


@pytest.mark.parametrize("scheme", ["indirect_feedback", "odometry_gyro"])
def test_issue_9s_command_runs_as_given_identified_and_without_a_gate_override(
    tmp_path: Path, scheme: str
) -> None:
    """Issue 9's command verbatim: tuning=identified, no gating= (no magnetometer in the bag:
    the default field-strength gate gives way to its χ² fallback), scored against the GPS."""
    write_synthetic_bag(tmp_path)
    done = fusion_arch(
        *BAG_ARGS,
        "tuning=identified",
        f"scheme={scheme}",
        "metrics.align=se2",
        "output.trajectories=tum",
        "hydra.run.dir=job",
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    assert "(se2-aligned)" in done.stdout
    table = pd.read_parquet(tmp_path / "job" / "results.parquet")
    assert table["tuning"].tolist() == ["identified"] and not table["diverged"].any()
    assert float(table["ate_rmse_m"].iloc[0]) < 0.05  # noise-free sensors: on the GPS track
    assert (tmp_path / "job" / "trajectories" / "run_0000_estimate_at_reference.tum").is_file()


def test_wrong_mount_is_visible_in_the_score(tmp_path: Path) -> None:
    write_synthetic_bag(tmp_path)
    args = [a for a in BAG_ARGS if "mount" not in a]
    done = fusion_arch(
        *args,
        "dataset.imu_mount_yaw_pitch_roll_deg=[0,0,0]",
        "scheme=indirect_feedback",
        "gating=none",
        "hydra.run.dir=job",
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    ate = float(pd.read_parquet(tmp_path / "job" / "results.parquet")["ate_rmse_m"].iloc[0])
    assert ate > 0.1, ate  # a gyro upside down and a compass 90° off cannot be aligned away


def test_bad_bag_input_is_one_line_on_the_command_line(tmp_path: Path) -> None:
    write_synthetic_bag(tmp_path)
    swapped = [a.replace(ODOM, "@").replace(IMU, ODOM).replace("@", IMU) for a in BAG_ARGS]
    for args, message in (
        (
            swapped,
            "odometry_topic='/imu/data' is sensor_msgs/msg/Imu; allowed: nav_msgs/msg/Odometry",
        ),
        (["dataset=rosbag", "dataset.path=synthetic.bag"], "odometry_topic is required"),
        ([*BAG_ARGS, "metrics.align=umeyama"], "metrics.align must be one of none, first_pose"),
    ):
        done = fusion_arch(*args, "scheme=dead_reckoning", "hydra.run.dir=job", cwd=tmp_path)
        assert done.returncode == 2, done.stderr
        lines = done.stderr.strip().splitlines()
        assert lines[-1].startswith("fusion-arch: error: ") and message in lines[-1], lines
        assert "Traceback" not in done.stderr
