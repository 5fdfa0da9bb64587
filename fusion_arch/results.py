"""Results store of one job: ``results.parquet``, ``meta.json`` and ``series.npz`` (atomic writes).

One job is one configuration × K Monte Carlo runs. ``results.parquet`` has one row per run: the
configuration keys (:data:`CONFIG_KEYS`) and every metric of :mod:`fusion_arch.metrics`.
``meta.json`` records the resolved configuration, package versions, git revision and timings.
``series.npz`` holds the time series the report's figures need. Every file is written to a
temporary name in the same folder and renamed, so a crashed or killed job never leaves a
half-written table behind. Optional TUM export (``output.trajectories=tum``, :func:`export_tum`)
writes "t x y z qx qy qz qw" files into ``trajectories/`` for evo.
"""

from __future__ import annotations

import functools
import json
import os
import platform
import subprocess
import tempfile
from collections.abc import Callable, Mapping, Sequence
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fusion_arch.estimate import Estimate
from fusion_arch.log import Reference, SensorLog
from fusion_arch.metrics.association import associate
from fusion_arch.truth_sampling import pose_at

#: Version 2 added the config keys ``faults`` and ``plausibility``, the ``implausible_<stream>``
#: counts and ``batch_cpu_s_per_sim_s``; ``cpu_s_per_sim_s`` became NaN in jobs of K > 1 runs.
#: Version 3 added the config key ``tuning`` (what the filter assumed: conf/tuning).
#: Version 4 added ``parameter_bound_hits`` (parameter estimates clipped onto their bounds).
RESULTS_SCHEMA = "fusion_arch.results/4"
CONFIG_KEYS = (
    "scheme",
    "scenario",
    "sensors",
    "gating",
    "filter_rate_hz",
    "backend",
    "faults",
    "plausibility",
    "tuning",
    "seed",
    "run",
)
#: dtype of every configuration key column (the metric columns' dtypes are in the registry).
CONFIG_KEY_DTYPES: dict[str, str] = {
    "scheme": "string",
    "scenario": "string",
    "sensors": "string",
    "gating": "string",
    "filter_rate_hz": "float64",
    "backend": "string",
    "faults": "string",
    "plausibility": "string",
    "tuning": "string",
    "seed": "int64",
    "run": "int64",
}
PACKAGES = (
    "numpy",
    "scipy",
    "filterpy",
    "pandas",
    "pyarrow",
    "hydra-core",
    "omegaconf",
    "fusion_arch",
    "threadpoolctl",
)


def results_schema() -> dict[str, str]:
    """Column name -> dtype ("string", "float64", "int64", "bool") of results.parquet."""
    from fusion_arch.metrics.registry import METRICS

    return {**CONFIG_KEY_DTYPES, **{m.name: m.dtype for m in METRICS}}


def atomic_write(path: Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it over ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def package_versions() -> dict[str, str]:
    """The versions of Python and :data:`PACKAGES` this process runs (looked up once per process:
    reading the installed metadata took ≈ 15 ms per job of a sweep)."""
    return dict(_installed_versions())


@functools.cache
def _installed_versions() -> tuple[tuple[str, str], ...]:
    versions = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return tuple(versions.items())


def git_revision(repo: Path | None = None) -> str | None:
    """The checkout's commit (with ``-dirty`` when it has local changes), or None outside git."""
    repo = repo or Path(__file__).resolve().parents[1]
    if not (repo / ".git").exists():  # an installed package, not a checkout
        return None
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True, timeout=10
        )
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(
            ["git", "status", "--porcelain"], cwd=repo, capture_output=True, text=True, timeout=10
        )
        return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return None


def results_table(
    config_keys: Mapping[str, Any], run_indices: list[int], metrics: pd.DataFrame
) -> pd.DataFrame:
    """Config keys (one value per job, plus the run index) followed by the metric columns."""
    keys = pd.DataFrame({k: [config_keys[k]] * len(run_indices) for k in CONFIG_KEYS if k != "run"})
    keys.insert(len(keys.columns), "run", np.asarray(run_indices, dtype=np.int64))
    return pd.concat([keys, metrics.reset_index(drop=True)], axis=1)


def write_job(
    out_dir: Path,
    table: pd.DataFrame,
    meta: Mapping[str, Any],
    series: Mapping[str, np.ndarray] | None,
    extra_files: Sequence[Path] = (),
) -> list[Path]:
    """Write results.parquet (and series.npz), then meta.json, atomically into ``out_dir``.

    ``meta.json`` comes last and lists every file of the job (``extra_files``: others already
    written, e.g. TUM trajectories), with ``status: complete``: a job folder whose meta.json is
    missing is incomplete, whatever else it holds.
    """
    written = [
        atomic_write(out_dir / "results.parquet", lambda p: table.to_parquet(p, index=False))
    ]
    if series is not None:
        written.append(atomic_write(out_dir / "series.npz", lambda p: _savez(p, series)))
    files = [p.relative_to(out_dir).as_posix() for p in [*written, *extra_files]]
    document = {
        "schema": RESULTS_SCHEMA,
        "status": "complete",
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "files": files,
        **meta,
    }
    text = json.dumps(document, indent=2, sort_keys=True, default=_json_default)
    written.append(atomic_write(out_dir / "meta.json", lambda p: p.write_text(text + "\n")))
    return written


def _savez(path: Path, series: Mapping[str, np.ndarray]) -> None:
    with open(path, "wb") as handle:
        np.savez_compressed(handle, **{k: np.asarray(v) for k, v in series.items()})


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def export_tum(
    out_dir: Path, log: SensorLog, estimate: Estimate, runs: int | None = None
) -> list[Path]:
    """TUM files of the job in ``out_dir/trajectories/`` (planar poses: z = 0, yaw quaternion).

    Files are named by the run index of the Monte Carlo study (``log.meta["run_indices"]``), so
    the chunks of a large job write disjoint files.

    * ``run_<r>_estimate.tum``: each run's estimate on its own grid (the log's odometry frame);
    * with truth: ``run_<r>_truth.tum``, the truth at the estimate's stamps
      (``evo_ape tum run_0000_truth.tum run_0000_estimate.tum``);
    * with a reference: ``reference.tum``, the reference as loaded, in its own frame (a reference
      without heading, such as GPS, gets the identity orientation: score translation only, which
      is ``evo_ape``'s default), and ``run_<r>_estimate_at_reference.tum``, the estimate
      interpolated at the reference stamps inside its span — the pairs ``ate_rmse_m`` is computed
      on, so ``evo_ape tum reference.tum run_0000_estimate_at_reference.tum --align`` reproduces
      it for ``metrics.align=se2`` (``--align_origin`` for ``first_pose``, neither for ``none``);
      a simulation's per-run reference (simulated GPS) is written per run as
      ``run_<r>_reference.tum`` instead of one ``reference.tum``.

    A log with neither truth nor a reference (a bag recorded without ground truth) gets the
    estimates alone. Times are the log's (seconds from its start).
    """
    folder = out_dir / "trajectories"
    count = estimate.runs if runs is None else min(runs, estimate.runs)
    indices = [int(i) for i in log.meta.get("run_indices", range(estimate.runs))]
    files: list[tuple[str, np.ndarray, np.ndarray]] = []
    truth = pose_at(log.truth, estimate.t) if log.truth is not None else None
    reference = log.reference
    if reference is not None and not reference.per_run:
        files.append(("reference.tum", *_reference_poses(reference)))
    for r in range(count):
        run = indices[r]
        files.append((f"run_{run:04d}_estimate.tum", estimate.t, estimate.pose[r]))
        if truth is not None:
            files.append((f"run_{run:04d}_truth.tum", estimate.t, truth))
        if reference is not None:
            track = reference.for_run(r)
            if reference.per_run:
                files.append((f"run_{run:04d}_reference.tum", *_reference_poses(track)))
            pairs = associate(track, estimate.t, estimate.pose[r])
            files.append((f"run_{run:04d}_estimate_at_reference.tum", pairs.t, pairs.estimate_pose))
    written = []
    for name, t, poses in files:
        text = tum_lines(t, poses)
        written.append(atomic_write(folder / name, lambda p, text=text: p.write_text(text)))
    return written


def _reference_poses(reference: Reference) -> tuple[np.ndarray, np.ndarray]:
    """Stamps and planar poses of a single reference track (heading 0 where it has none)."""
    heading = reference.heading if reference.heading is not None else np.zeros(reference.t.size)
    return reference.t, np.column_stack([reference.position, heading])


def tum_lines(t: np.ndarray, poses: np.ndarray) -> str:
    """TUM text of planar poses (T, 3): "t x y 0 0 0 sin(θ/2) cos(θ/2)" a line, 9 decimals."""
    half = 0.5 * poses[:, 2]
    rows = np.column_stack(
        [
            t,
            poses[:, 0],
            poses[:, 1],
            np.zeros_like(t),
            np.zeros_like(t),
            np.zeros_like(t),
            np.sin(half),
            np.cos(half),
        ]
    )
    return "".join(" ".join(f"{v:.9f}" for v in row) + "\n" for row in rows)
