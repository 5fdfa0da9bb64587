"""TUM export of a job: estimates always; truth and reference files where the log has them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from estimate_support import pose_only_estimate

from fusion_arch.log import Reference, SensorLog, Stream
from fusion_arch.results import export_tum


def _log(reference: Reference | None) -> SensorLog:
    t = np.linspace(0.0, 10.0, 101)
    stream = Stream(t=t, values=np.zeros((2, t.size, 2)), attrs={"rate_hz": 10.0})
    return SensorLog(
        streams={"encoders": stream},
        initial_pose=np.zeros(3),
        nominal_track_width_m=0.4,
        reference=reference,
    )


def _rows(path: Path) -> np.ndarray:
    return np.loadtxt(path, ndmin=2)


def test_without_truth_or_reference_only_estimates_are_written(tmp_path: Path) -> None:
    t = np.linspace(0.0, 10.0, 101)
    pose = np.stack([np.stack([t, 0.1 * t, 0.01 * t], 1)] * 2)
    written = export_tum(tmp_path, _log(None), pose_only_estimate(t, pose))
    assert sorted(p.name for p in written) == ["run_0000_estimate.tum", "run_0001_estimate.tum"]
    rows = _rows(tmp_path / "trajectories" / "run_0001_estimate.tum")
    np.testing.assert_allclose(rows[:, :3], np.column_stack([t, t, 0.1 * t]), atol=1e-9)
    np.testing.assert_allclose(2 * np.arctan2(rows[:, 6], rows[:, 7]), 0.01 * t, atol=1e-8)


def test_reference_and_the_estimate_at_its_stamps(tmp_path: Path) -> None:
    t = np.linspace(0.0, 10.0, 101)
    pose = np.stack([t, 0.1 * t, 0.01 * t], 1)[None]
    ref_t = np.arange(-1.05, 11.0, 0.5)
    reference = Reference(t=ref_t, position=np.column_stack([ref_t, -ref_t]))  # no heading
    export_tum(tmp_path, _log(reference), pose_only_estimate(t, pose))
    folder = tmp_path / "trajectories"
    assert sorted(p.name for p in folder.iterdir()) == [
        "reference.tum",
        "run_0000_estimate.tum",
        "run_0000_estimate_at_reference.tum",
    ]
    ref_rows = _rows(folder / "reference.tum")
    np.testing.assert_allclose(ref_rows[:, :3], np.column_stack([ref_t, ref_t, -ref_t]), atol=1e-9)
    np.testing.assert_array_equal(ref_rows[:, 4:], np.tile([0.0, 0.0, 0.0, 1.0], (ref_t.size, 1)))
    at = _rows(folder / "run_0000_estimate_at_reference.tum")
    inside = ref_t[(ref_t >= 0) & (ref_t <= 10)]
    np.testing.assert_allclose(at[:, 0], inside, atol=1e-9)
    np.testing.assert_allclose(at[:, 1:3], np.column_stack([inside, 0.1 * inside]), atol=1e-9)
