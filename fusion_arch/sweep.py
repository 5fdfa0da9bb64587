"""Sweeps that lose nothing: the sweep's job list, resumable jobs, failures that stay local.

A Hydra multirun writes one folder per job below ``hydra.sweep.dir``. This module adds:

* **The job list** ``sweep.json`` (:data:`MANIFEST_FILE`), written before the first job starts by
  :class:`SweepCallback` (a Hydra callback, ``hydra.callbacks.fusion_arch`` in
  ``conf/config.yaml``): every job's number and overrides, and the sweep's *identity*, a hash of
  the jobs' overrides without the ones that cannot change a result (``hydra…``, ``job.…``,
  ``output.overwrite``, ``debug``). The report reads it to say "N of M jobs".
* **A guard**: a sweep folder that holds a different sweep (another identity, or job folders
  without a job list) is refused with one line unless ``output.overwrite=true``, which removes the
  old job folders first. The same sweep rerun into its folder resumes it.
* **Resumable jobs**: a job whose folder holds a complete result (``meta.json`` with
  ``status: complete``, the same :func:`config_hash` of the resolved job config, every file it
  lists, and ``mc.runs`` rows) is skipped; a missing or partial one is redone from scratch, so no
  row is ever duplicated.
* **Local failures**: a failing job writes ``error.json`` (:data:`ERROR_FILE`: what failed, why,
  the traceback of a bug) into its folder and the sweep carries on; at the end the callback
  raises :class:`SweepIncomplete` naming the failed and missing jobs (one line, exit status 1).
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
import traceback
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from fusion_arch.errors import SweepError, UserError, one_line
from fusion_arch.results import atomic_write

try:  # Hydra's callback API (hydra-core >= 1.1)
    from hydra.experimental.callback import Callback
except ImportError:  # pragma: no cover - hydra-core is pinned to 1.3
    Callback = object  # type: ignore[assignment,misc]

__all__ = [
    "ERROR_FILE",
    "MANIFEST_FILE",
    "META_FILE",
    "RESULTS_FILE",
    "JobRecord",
    "SweepCallback",
    "SweepIncomplete",
    "config_hash",
    "is_complete",
    "read_manifest",
    "sweep_jobs",
    "write_error",
]

MANIFEST_FILE = "sweep.json"
MANIFEST_FORMAT = "fusion_arch.sweep/1"
ERROR_FILE = "error.json"
META_FILE = "meta.json"
RESULTS_FILE = "results.parquet"
#: Override keys (prefixes) that cannot change a job's results.
IGNORED_KEYS = ("hydra", "job.", "job=", "output.overwrite", "debug", "output.dir")
#: Config keys left out of a job's config hash (runner settings, not the experiment).
UNHASHED_KEYS = ("debug", "job")
UNHASHED_OUTPUT_KEYS = ("overwrite", "dir")


class SweepIncomplete(Exception):
    """Some jobs of a sweep failed or did not run; the message is one line (exit status 1)."""


def _is_ignored(override: str) -> bool:
    key = override.lstrip("+~").split("=", 1)[0]
    return any(key == p.rstrip(".=") or key.startswith(p) for p in IGNORED_KEYS)


def config_hash(cfg: DictConfig | Mapping[str, Any]) -> str:
    """SHA-256 of the resolved job config without the runner's own settings."""
    if isinstance(cfg, DictConfig):
        data = OmegaConf.to_container(cfg, resolve=True)
    else:
        data = dict(cfg)
    assert isinstance(data, dict)
    data = {k: v for k, v in data.items() if k not in UNHASHED_KEYS and k != "hydra"}
    if isinstance(data.get("output"), dict):
        data["output"] = {k: v for k, v in data["output"].items() if k not in UNHASHED_OUTPUT_KEYS}
    text = json.dumps(data, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


# ------------------------------------------------------------------------------ the job list
def sweep_jobs(config: DictConfig) -> list[list[str]] | None:
    """Every job's overrides, in job-number order, as Hydra's basic sweeper will launch them.

    ``glob(…)`` sweeps (``scheme: glob(*)`` in the studies) are expanded with the running Hydra's
    config loader, as the sweeper expands them. None when the sweeper is neither the basic one
    nor the project's (``hydra_plugins.fusion_arch_sweeper``, the basic one validating less: the
    same jobs in the same order) or the overrides cannot be parsed: the sweep then has no job list
    and the report counts only the folders.
    """
    sweeper = OmegaConf.select(config, "hydra.sweeper._target_", default="")
    if sweeper and not str(sweeper).endswith(("BasicSweeper", "FusionArchSweeper")):
        return None
    try:
        from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
        from hydra.core.override_parser.overrides_parser import OverridesParser

        params = OmegaConf.select(config, "hydra.sweeper.params", default=None) or {}
        arguments = [f"{k}={v}" for k, v in params.items()]
        arguments += [str(o) for o in OmegaConf.select(config, "hydra.overrides.task") or []]
        overrides = OverridesParser.create(config_loader=_config_loader()).parse_overrides(
            arguments
        )
        batches = BasicSweeper.split_arguments(overrides, None)
    except Exception:  # glob sweeps and other sweepers: no job list
        return None
    return [list(job) for batch in batches for job in batch]


def _config_loader() -> Any:
    """The running Hydra's config loader (None outside a Hydra run: no glob expansion)."""
    from hydra.core.global_hydra import GlobalHydra

    hydra_instance = GlobalHydra.instance()
    return hydra_instance.config_loader() if hydra_instance.is_initialized() else None


def sweep_identity(jobs: Sequence[Sequence[str]] | None, base: Sequence[str]) -> str:
    """Hash of what defines the sweep's results: every job's overrides (ignored keys dropped)."""
    relevant = [sorted(o for o in job if not _is_ignored(o)) for job in jobs or [base]]
    return hashlib.sha256(json.dumps(relevant).encode()).hexdigest()


def read_manifest(sweep_dir: Path) -> dict[str, Any] | None:
    """The sweep's ``sweep.json``, or None if absent or unreadable."""
    path = Path(sweep_dir) / MANIFEST_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if not isinstance(data, dict) or data.get("format") != MANIFEST_FORMAT:
        return None
    return data


def _job_folders(sweep_dir: Path) -> list[Path]:
    """Sub-folders that look like job folders (results, metadata, error marker or .hydra)."""
    if not sweep_dir.is_dir():
        return []
    marks = (RESULTS_FILE, META_FILE, ERROR_FILE, ".hydra")
    return sorted(
        p for p in sweep_dir.iterdir() if p.is_dir() and any((p / m).exists() for m in marks)
    )


def prepare_sweep(config: DictConfig) -> dict[str, Any]:
    """Check the sweep folder against this sweep and write its job list (module doc)."""
    sweep_dir = Path(str(config.hydra.sweep.dir))
    base = [str(o) for o in OmegaConf.select(config, "hydra.overrides.task") or []]
    jobs = sweep_jobs(config)
    identity = sweep_identity(jobs, base)
    overwrite = bool(OmegaConf.select(config, "output.overwrite", default=False))
    existing = read_manifest(sweep_dir)
    folders = _job_folders(sweep_dir)
    different = (existing is not None and existing.get("identity") != identity) or (
        existing is None and bool(folders)
    )
    if different and not overwrite:
        what = (
            f"a different sweep ({len(existing.get('jobs') or [])} jobs: "
            f"{' '.join(existing.get('overrides') or []) or 'no overrides'})"
            if existing is not None
            else f"{len(folders)} job folder(s) without a job list ({MANIFEST_FILE})"
        )
        raise SweepError(
            f"hydra.sweep.dir={sweep_dir} holds {what}; allowed: a new folder, the same sweep"
            " (to resume it), or output.overwrite=true to replace it"
        )
    if overwrite:
        for folder in folders:
            shutil.rmtree(folder)
        for name in (MANIFEST_FILE, "multirun.yaml"):
            (sweep_dir / name).unlink(missing_ok=True)
    manifest = {
        "format": MANIFEST_FORMAT,
        "identity": identity,
        "overrides": base,
        "created_utc": (existing or {}).get("created_utc")
        or datetime.now(UTC).isoformat(timespec="seconds"),
        "jobs": None if jobs is None else [{"num": i, "overrides": o} for i, o in enumerate(jobs)],
    }
    if existing is not None and not different and not overwrite:
        manifest["resumed_utc"] = datetime.now(UTC).isoformat(timespec="seconds")
    text = json.dumps(manifest, indent=2)
    atomic_write(sweep_dir / MANIFEST_FILE, lambda p: p.write_text(text + "\n"))
    return manifest


# ------------------------------------------------------------------------------ job state
def is_complete(job_dir: Path, job_config_hash: str, runs: int | None) -> bool:
    """The folder holds this job's complete result (module doc)."""
    try:
        meta = json.loads((job_dir / META_FILE).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return False
    if not isinstance(meta, dict) or meta.get("status") != "complete":
        return False
    if meta.get("config_hash") != job_config_hash:
        return False
    files = meta.get("files")
    if not isinstance(files, list) or not all((job_dir / str(f)).is_file() for f in files):
        return False
    if runs is None:
        return True
    try:
        import pyarrow.parquet as pq

        return pq.ParquetFile(job_dir / RESULTS_FILE).metadata.num_rows == int(runs)
    except Exception:  # unreadable or truncated: redo the job
        return False


def clear_job(job_dir: Path) -> None:
    """Remove what a previous attempt left: completion marker, error marker, temporary files."""
    for name in (META_FILE, ERROR_FILE):
        (job_dir / name).unlink(missing_ok=True)
    if job_dir.is_dir():
        for leftover in job_dir.glob(".*.*"):
            if leftover.is_file() and not leftover.name.startswith(".write-probe"):
                leftover.unlink(missing_ok=True)


def write_error(
    job_dir: Path, exc: BaseException, job: Mapping[str, Any], job_config_hash: str | None
) -> Path:
    """``error.json``: what failed (the job), why (the error), and a bug's traceback."""
    user = isinstance(exc, UserError)
    document = {
        "status": "failed",
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "job": dict(job),
        "config_hash": job_config_hash,
        "error": type(exc).__name__,
        "message": one_line(exc),
        "user_error": user,
        "traceback": None if user else "".join(traceback.format_exception(exc)),
    }
    text = json.dumps(document, indent=2, default=str)
    return atomic_write(job_dir / ERROR_FILE, lambda p: p.write_text(text + "\n"))


# ------------------------------------------------------------------------------ the end
@dataclass(frozen=True)
class JobRecord:
    """What a sweep folder says about one job."""

    num: int | None
    folder: Path | None
    overrides: list[str]
    state: str  # "complete", "failed", "missing"
    message: str = ""

    def label(self) -> str:
        relevant = " ".join(o for o in self.overrides if not _is_ignored(o))
        return f"{self.num if self.num is not None else '?'} ({relevant or 'no overrides'})"


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    return data if isinstance(data, dict) else None


def job_records(sweep_dir: Path) -> tuple[list[JobRecord], dict[str, Any] | None]:
    """Every job of the sweep's job list (or every job folder without one) with its state."""
    sweep_dir = Path(sweep_dir)
    manifest = read_manifest(sweep_dir)
    by_num: dict[int, JobRecord] = {}
    loose: list[JobRecord] = []
    for folder in _job_folders(sweep_dir):
        meta, error = _read_json(folder / META_FILE), _read_json(folder / ERROR_FILE)
        info = (meta or error or {}).get("job") or {}
        num = info.get("num") if isinstance(info.get("num"), int) else None
        if num is None and folder.name.isdigit():
            num = int(folder.name)
        overrides = [str(o) for o in info.get("overrides") or []]
        if error is not None:
            record = JobRecord(num, folder, overrides, "failed", str(error.get("message", "")))
        elif meta is not None and meta.get("status") == "complete":
            record = JobRecord(num, folder, overrides, "complete")
        else:
            record = JobRecord(num, folder, overrides, "missing", "incomplete folder")
        if num is None:
            loose.append(record)
        else:
            by_num[num] = record
    if manifest is None or manifest.get("jobs") is None:
        return [*sorted(by_num.values(), key=lambda r: r.num or 0), *loose], manifest
    records = []
    for job in manifest["jobs"]:
        num, overrides = int(job["num"]), [str(o) for o in job["overrides"]]
        found = by_num.get(num)
        records.append(
            JobRecord(num, found.folder, overrides, found.state, found.message)
            if found is not None
            else JobRecord(num, None, overrides, "missing", "never started")
        )
    return records, manifest


def incomplete_summary(records: Sequence[JobRecord]) -> str | None:
    """One line naming the failed and missing jobs, or None when every job is complete."""
    failed = [r for r in records if r.state == "failed"]
    missing = [r for r in records if r.state == "missing"]
    if not failed and not missing:
        return None
    parts = []
    if failed:
        first = failed[0]
        where = f"; see {first.folder / ERROR_FILE}" if first.folder is not None else ""
        names = ", ".join(r.label() for r in failed)
        parts.append(f"{len(failed)} failed: {names} — job {first.num}: {first.message}{where}")
    if missing:
        parts.append(f"{len(missing)} did not finish: {', '.join(r.label() for r in missing)}")
    done = sum(r.state == "complete" for r in records)
    return f"{done} of {len(records)} jobs complete; " + "; ".join(parts)


def _exit(status: int, message: str) -> None:
    """End the sweep with one line on stderr.

    Hydra turns an exception raised by a callback into a warning and carries on, so the callbacks
    end the process themselves (SystemExit is not an Exception).
    """
    print(f"fusion-arch: error: {one_line(message)}", file=sys.stderr, flush=True)
    raise SystemExit(status)


class SweepCallback(Callback):  # type: ignore[misc,valid-type]
    """Hydra callback: the sweep guard and job list at the start, the summary at the end.

    A refused sweep folder ends the command with status 2 before any job starts; failed or
    missing jobs end it with status 1 after the last job, one line naming them.
    """

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        try:
            prepare_sweep(config)
        except UserError as exc:
            _exit(2, str(exc))

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        records, _ = job_records(Path(str(config.hydra.sweep.dir)))
        summary = incomplete_summary(records)
        if summary is not None:
            _exit(1, summary)
