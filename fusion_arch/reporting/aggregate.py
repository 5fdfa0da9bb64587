"""Aggregate the job folders of a Hydra sweep into one results table and a summary.

A sweep folder holds one sub-folder per job, each with ``results.parquet`` (one row per Monte Carlo
run), ``meta.json`` and ``series.npz`` (:mod:`fusion_arch.results`; the columns and their types in
:func:`fusion_arch.results.results_schema` and :mod:`fusion_arch.metrics.registry`).
:func:`load_sweep` finds every ``results.parquet`` below the folder, checks it against that
schema, refuses duplicated runs, concatenates them with pandas, tags each row with its job
folder and counts the jobs against the sweep's job list (``sweep.json``); :func:`summarize` reduces the
runs of each configuration to the mean and the two-sided 95 % Student-t confidence interval of the
mean (Montgomery & Runger, *Applied Statistics and Probability for Engineers*, §8.2):

    x̄ ± t_{0.975, n−1} · s / √n,      s the sample standard deviation (ddof = 1),

over the n finite values. The cost columns (``cpu_s_per_sim_s``, ``flops_per_sim_s``) are measured
once per job and repeated in its rows, so they are reduced over one value per job, not per run.
"""

from __future__ import annotations

import functools
import json
import math
import zipfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fusion_arch.metrics.registry import COST_METRICS as COST_METRIC_DEFINITIONS
from fusion_arch.metrics.registry import metrics_in
from fusion_arch.results import CONFIG_KEYS, results_schema
from fusion_arch.sweep import JobRecord, job_records

__all__ = [
    "CONFIG_KEYS",
    "COST_METRICS",
    "COUNT_METRICS",
    "GROUP_KEYS",
    "INPUT_METRICS",
    "MAIN_METRICS",
    "PARAMETER_METRICS",
    "Job",
    "ReportError",
    "Statistic",
    "Sweep",
    "load_series",
    "load_sweep",
    "mean_confidence_interval",
    "nearest_rate_rows",
    "statistic",
    "study_keys",
    "summarize",
    "t_quantile",
    "varying_study_keys",
]

#: One summary row per combination of these keys (plus ``backend``, ``faults`` and
#: ``plausibility`` when a sweep varies them).
GROUP_KEYS: tuple[str, ...] = ("scenario", "sensors", "gating", "scheme", "filter_rate_hz")
#: Keys added to GROUP_KEYS (after ``gating``/``scheme``) only when a sweep varies them.
OPTIONAL_GROUP_KEYS: tuple[str, ...] = ("faults", "plausibility", "tuning", "backend")
#: Values of the optional keys for results written before they existed.
LEGACY_KEY_VALUES = {
    "faults": "none",
    "plausibility": "none",
    "tuning": "matched",
    "backend": "unknown",
}
#: Measured once per job (same value in every row of the job) — the registry's cost group.
COST_METRICS: tuple[str, ...] = tuple(m.name for m in COST_METRIC_DEFINITIONS)
#: The metrics of the summary tables, in table order (registry: accuracy, consistency, cost).
MAIN_METRICS: tuple[str, ...] = tuple(
    m.name for group in ("accuracy", "consistency", "cost") for m in metrics_in(group)
)
#: Estimated-minus-true sensor parameters at the end of a run (summary.csv only).
PARAMETER_METRICS: tuple[str, ...] = tuple(m.name for m in metrics_in("parameters"))
#: Readings removed by the plausibility step (summary.csv only).
INPUT_METRICS: tuple[str, ...] = tuple(m.name for m in metrics_in("inputs"))
#: The numeric status counts (parameter estimates clipped onto their bounds).
COUNT_METRICS: tuple[str, ...] = tuple(
    m.name for m in metrics_in("status") if m.dtype in ("int64", "float64")
)

RESULTS_FILE = "results.parquet"
META_FILE = "meta.json"
SERIES_FILE = "series.npz"
CONFIDENCE = 0.95


class ReportError(Exception):
    """A problem with what the user gave the report command; reported as one line, exit 2."""


@dataclass(frozen=True)
class Statistic:
    """Mean of the n finite values and the half-width of its 95 % confidence interval.

    ``half_width`` is NaN when n < 2 (no spread estimate); ``mean`` is NaN when n = 0.
    """

    n: int
    mean: float
    half_width: float

    @property
    def low(self) -> float:
        return self.mean - self.half_width

    @property
    def high(self) -> float:
        return self.mean + self.half_width

    @property
    def has_interval(self) -> bool:
        return self.n >= 2 and math.isfinite(self.half_width)


@functools.lru_cache(maxsize=256)
def t_quantile(dof: int) -> float:
    """Two-sided 95 % Student-t quantile ``t.ppf(0.975, dof)``.

    scipy.stats is imported here, not at module level: it takes a second to import, and the
    report command should answer a wrong path at once.
    """
    from scipy.stats import t as student_t

    return float(student_t.ppf(0.5 + CONFIDENCE / 2, dof))


def mean_confidence_interval(values: Iterable[float] | np.ndarray) -> Statistic:
    """Student-t 95 % interval of the mean of the finite ``values`` (module doc)."""
    series = pd.Series(np.asarray(values, dtype=object).ravel())
    data = pd.to_numeric(series, errors="coerce").to_numpy(dtype=float, na_value=np.nan)
    data = data[np.isfinite(data)]
    n = int(data.size)
    if n == 0:
        return Statistic(0, math.nan, math.nan)
    mean = float(np.mean(data))
    if n == 1:
        return Statistic(1, mean, math.nan)
    spread = float(np.std(data, ddof=1))
    half = t_quantile(n - 1) * spread / math.sqrt(n)
    return Statistic(n, mean, half)


@dataclass(frozen=True)
class Job:
    """One job folder of the sweep: where it is, its configuration and its metadata."""

    path: Path
    name: str
    config: dict[str, Any]
    meta: dict[str, Any] | None
    runs: int

    @property
    def series_path(self) -> Path | None:
        path = self.path / SERIES_FILE
        return path if path.is_file() else None

    def label(self) -> str:
        """``job 3 (indirect_feedback, 10 Hz)``."""
        rate = self.config.get("filter_rate_hz")
        rate_text = f", {_plain(float(rate))} Hz" if isinstance(rate, int | float) else ""
        return f"job {self.name} ({self.config.get('scheme', '?')}{rate_text})"


@dataclass
class Sweep:
    """Every run of a sweep (``runs``: the concatenated results, column ``job`` = job name).

    ``expected_jobs``: the number of jobs the sweep's job lists (``sweep.json``) name, None
    without one; ``missing``: the jobs of those lists without usable results; ``problems``: what
    ``--strict`` fails on (incomplete sweep, unreadable or mistyped results), each also in
    ``notes``.
    """

    root: Path
    runs: pd.DataFrame
    jobs: list[Job]
    notes: list[str] = field(default_factory=list)
    multirun: dict[str, Any] | None = None
    expected_jobs: int | None = None
    missing: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        return self.expected_jobs is None or (
            not self.missing and len(self.jobs) >= self.expected_jobs
        )

    def coverage(self) -> str:
        """``19 of 42 jobs`` (or ``19 jobs`` without a job list)."""
        if self.expected_jobs is None:
            return f"{len(self.jobs)} jobs (the folder has no job list, sweep.json)"
        return f"{len(self.jobs)} of {self.expected_jobs} jobs"

    @property
    def group_keys(self) -> tuple[str, ...]:
        """GROUP_KEYS, plus ``faults``/``plausibility``/``tuning`` after ``gating`` and ``backend``
        after ``scheme`` where the sweep has more than one value of them."""

        def varies(key: str) -> bool:
            return key in self.runs and self.runs[key].nunique(dropna=False) > 1

        scenario, sensors, gating, scheme, rate = GROUP_KEYS
        inputs = tuple(k for k in ("faults", "plausibility", "tuning") if varies(k))
        backend = ("backend",) if varies("backend") else ()
        return (scenario, sensors, gating, *inputs, scheme, *backend, rate)

    @property
    def study_keys(self) -> tuple[str, ...]:
        """The keys that define one study slice: the group keys without scheme and rate."""
        return study_keys(self.group_keys)

    def job(self, name: str) -> Job:
        return next(j for j in self.jobs if j.name == name)


def study_keys(group_keys: Sequence[str]) -> tuple[str, ...]:
    """``group_keys`` without ``scheme`` and ``filter_rate_hz`` (what a figure holds fixed)."""
    return tuple(k for k in group_keys if k not in ("scheme", "filter_rate_hz"))


def _plain(value: Any) -> Any:
    if isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def _is_hidden(path: Path, root: Path) -> bool:
    return any(part.startswith(".") for part in path.relative_to(root).parts)


def _read_meta(folder: Path, name: str, notes: list[str]) -> dict[str, Any] | None:
    path = folder / META_FILE
    if not path.is_file():
        notes.append(f"`{name}/` has no {META_FILE}.")
        return None
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        notes.append(f"`{name}/{META_FILE}` is unreadable ({exc.__class__.__name__}).")
        return None
    return meta if isinstance(meta, dict) else None


def _read_results(
    path: Path, name: str, notes: list[str], problems: list[str]
) -> pd.DataFrame | None:
    try:
        frame = pd.read_parquet(path)
    except (OSError, ValueError) as exc:
        problem = f"`{name}/{RESULTS_FILE}` is unreadable and was ignored ({_one_line(exc)})."
        notes.append(problem)
        problems.append(problem)
        return None
    mistyped = schema_violations(frame)
    if mistyped:
        problem = (
            f"`{name}/{RESULTS_FILE}` does not match the results schema and was ignored:"
            f" {'; '.join(mistyped)}."
        )
        notes.append(problem)
        problems.append(problem)
        return None
    missing = [c for c in (*CONFIG_KEYS[:5], "final_err_m") if c not in frame.columns]
    if missing:
        notes.append(
            f"`{name}/{RESULTS_FILE}` lacks the column(s) {', '.join(missing)} and was ignored."
        )
        return None
    if frame.empty:
        notes.append(f"`{name}/{RESULTS_FILE}` has no rows and was ignored.")
        return None
    return frame


_KINDS = {"float64": "fc", "int64": "iu", "bool": "b", "string": "OSU"}


def schema_violations(frame: pd.DataFrame) -> list[str]:
    """Columns whose dtype differs from the results schema (absent columns are not violations).

    float64 columns accept integers too; a string column holds str values only; ``diverged``
    stored as the text 'False' is refused, not read as True.
    """
    problems = []
    for column, dtype in results_schema().items():
        if column not in frame:
            continue
        series = frame[column]
        kind = series.dtype.kind
        ok = kind in _KINDS[dtype] or (dtype == "float64" and kind in "iub" and kind != "b")
        if dtype == "string" and ok and kind == "O":
            ok = bool(series.map(lambda v: isinstance(v, str)).all())
        if dtype == "float64" and kind == "O":
            ok = False
        if not ok:
            problems.append(f"column {column} is {series.dtype}, the schema says {dtype}")
    return problems


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text[:200] or exc.__class__.__name__


def _job_config(frame: pd.DataFrame) -> dict[str, Any]:
    first = frame.iloc[0]
    return {
        k: first[k].item() if hasattr(first[k], "item") else first[k]
        for k in CONFIG_KEYS
        if k in frame.columns and k != "run"
    }


def _normalise(frame: pd.DataFrame, notes: list[str]) -> pd.DataFrame:
    frame = frame.copy()
    for key in (
        "scheme",
        "scenario",
        "sensors",
        "gating",
        "backend",
        "faults",
        "plausibility",
        "tuning",
    ):
        if key not in frame:
            frame[key] = LEGACY_KEY_VALUES.get(key, "unknown")
        frame[key] = frame[key].fillna(LEGACY_KEY_VALUES.get(key, "unknown")).astype(str)
    frame["filter_rate_hz"] = pd.to_numeric(frame["filter_rate_hz"], errors="coerce").astype(float)
    numeric = (*MAIN_METRICS, *PARAMETER_METRICS, *INPUT_METRICS, *COUNT_METRICS)
    absent = [m for m in numeric if m not in frame]
    for metric in absent:
        frame[metric] = np.nan
    if absent:
        notes.append(f"Metric column(s) absent from every job, shown as n/a: {', '.join(absent)}.")
    for metric in numeric:
        frame[metric] = pd.to_numeric(frame[metric], errors="coerce").astype(float)
    diverged = frame["diverged"] if "diverged" in frame else pd.Series(False, index=frame.index)
    frame["diverged"] = diverged.astype(object).where(diverged.notna(), False).astype(bool)
    return frame


def _read_multirun(root: Path) -> dict[str, Any] | None:
    path = root / "multirun.yaml"
    if not path.is_file():
        return None
    try:
        from omegaconf import OmegaConf

        loaded = OmegaConf.to_container(OmegaConf.load(path), resolve=False)
    except Exception:  # any parse problem: the overrides are a nicety, not essential
        return None
    return loaded if isinstance(loaded, dict) else None


def _manifest_records(root: Path) -> list[tuple[Path, list[JobRecord]]]:
    """(sweep folder, its job records) for every job list (sweep.json) at or below ``root``."""
    folders = sorted(
        {p.parent for p in root.rglob("sweep.json") if not _is_hidden(p, root)},
        key=lambda p: _natural_key(p.relative_to(root).as_posix()),
    )
    out = []
    for folder in folders:
        records, manifest = job_records(folder)
        if manifest is not None and manifest.get("jobs") is not None:
            out.append((folder, records))
    return out


def _duplicate_check(runs: pd.DataFrame, jobs: list[Job]) -> None:
    """Refuse rows with the same configuration keys, seed and run (module doc)."""
    keys = [k for k in CONFIG_KEYS if k in runs.columns]
    duplicated = runs.duplicated(subset=keys, keep=False)
    if not duplicated.any():
        return
    clash = runs[duplicated]
    first = clash.iloc[0]
    same = clash[(clash[keys] == first[keys]).all(axis=1)]
    names = sorted(set(same["job"]), key=_natural_key)
    hashes = {
        (j.meta or {}).get("config_hash") for j in jobs if j.name in names and j.meta is not None
    }
    what = ", ".join(f"{k}={first[k]}" for k in keys if k not in ("run",))
    if len(names) == 1:
        reason = f"job {names[0]} holds run {first['run']} twice"
    elif len(hashes) > 1:
        reason = (
            f"jobs {', '.join(names)} have the same configuration keys but different"
            " configurations (an override the results table has no column for); report them"
            " from separate folders"
        )
    else:
        reason = (
            f"jobs {', '.join(names)} are copies of one job (the folder holds a sweep twice);"
            " remove the copies"
        )
    raise ReportError(
        f"duplicate runs: {len(clash)} rows share configuration, seed and run ({what},"
        f" run {first['run']}): {reason}"
    )


def load_sweep(sweep_dir: str | Path) -> Sweep:
    """Find and concatenate every job's results below ``sweep_dir``.

    Folders without ``results.parquet`` (``.hydra/``, failed jobs) are ignored; an unreadable
    results file, or one whose column types differ from the results schema, is noted and ignored
    (a *problem*, see :class:`Sweep`). The sweep's job lists (``sweep.json``) give the number of
    jobs expected. Raises :class:`ReportError` if nothing usable is found or if rows repeat the
    same configuration, seed and run (two copies of a job would narrow every interval).
    """
    root = Path(sweep_dir)
    hint = "run a sweep first (fusion-arch -m experiment=…)"
    if not root.is_dir():
        what = "is not a folder" if root.exists() else "does not exist"
        raise ReportError(f"no {RESULTS_FILE} under {root} (the path {what}); {hint}")
    notes: list[str] = []
    problems: list[str] = []
    frames: list[pd.DataFrame] = []
    jobs: list[Job] = []
    paths = sorted(
        (p for p in root.rglob(RESULTS_FILE) if not _is_hidden(p, root)),
        key=lambda p: _natural_key(p.parent.relative_to(root).as_posix()),
    )
    for path in paths:
        name = path.parent.relative_to(root).as_posix()
        frame = _read_results(path, name, notes, problems)
        if frame is None:
            continue
        frame = frame.assign(job=name)
        frames.append(frame)
        meta = _read_meta(path.parent, name, notes)
        jobs.append(Job(path.parent, name, _job_config(frame), meta, len(frame)))
    manifests = _manifest_records(root)
    expected = sum(len(records) for _, records in manifests) if manifests else None
    usable = {j.path.resolve() for j in jobs}
    missing = []
    for folder, records in manifests:
        for record in records:
            if record.folder is None or record.folder.resolve() not in usable:
                state = "failed" if record.state == "failed" else "no results"
                prefix = "" if folder == root else f"{folder.relative_to(root).as_posix()}/"
                missing.append(f"{prefix}{record.label()}: {state}")
    if not frames:
        raise ReportError(f"no {RESULTS_FILE} under {root}; {hint}")
    if missing:
        problem = (
            f"Incomplete sweep: {len(jobs)} of {expected} jobs have results; missing: "
            + "; ".join(missing)
        )
        notes.insert(0, problem)
        problems.insert(0, problem)
    runs = _normalise(pd.concat(frames, ignore_index=True), notes)
    _duplicate_check(runs, jobs)
    return Sweep(
        root=root,
        runs=runs,
        jobs=jobs,
        notes=notes,
        multirun=_read_multirun(root),
        expected_jobs=expected,
        missing=missing,
        problems=problems,
    )


def _natural_key(text: str) -> list[Any]:
    import re

    return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", text)]


def load_series(job: Job, notes: list[str] | None = None) -> dict[str, np.ndarray] | None:
    """The arrays of the job's ``series.npz``; None if it is missing, or unreadable (noted)."""
    path = job.series_path
    if path is None:
        return None
    problem = None
    try:
        with path.open("rb") as handle:
            data = np.load(handle, allow_pickle=False)
            if isinstance(data, np.lib.npyio.NpzFile):
                with data:
                    return {key: np.asarray(data[key]) for key in data.files}
            problem = "not an npz archive"
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        problem = _one_line(exc)
    if notes is not None:
        notes.append(f"{job.label()}: {SERIES_FILE} is unreadable ({problem}).")
    return None


def _statistic_columns(prefix: str, stat: Statistic) -> dict[str, float]:
    return {f"{prefix}_mean": stat.mean, f"{prefix}_ci95": stat.half_width, f"{prefix}_n": stat.n}


def summarize(sweep: Sweep, metrics: Sequence[str] | None = None) -> pd.DataFrame:
    """One row per configuration (:attr:`Sweep.group_keys`).

    Columns: the keys, ``n_runs``, ``n_jobs``, ``diverged_fraction``, then for every metric
    ``<metric>_mean``, ``<metric>_ci95`` (half-width of the 95 % interval, NaN for n < 2) and
    ``<metric>_n`` (finite values used). Cost metrics use one value per job.
    """
    metrics = (
        tuple(metrics)
        if metrics is not None
        else (*MAIN_METRICS, *PARAMETER_METRICS, *INPUT_METRICS, *COUNT_METRICS)
    )
    keys = list(sweep.group_keys)
    rows: list[dict[str, Any]] = []
    for key_values, group in sweep.runs.groupby(keys, sort=True, dropna=False):
        row: dict[str, Any] = dict(zip(keys, key_values, strict=True))
        row["n_runs"] = len(group)
        row["n_jobs"] = group["job"].nunique()
        row["diverged_fraction"] = float(group["diverged"].mean())
        for metric in metrics:
            if metric in COST_METRICS:
                values = group.groupby("job", sort=False)[metric].first()
            else:
                values = group[metric]
            row.update(_statistic_columns(metric, mean_confidence_interval(values.to_numpy())))
        rows.append(row)
    return pd.DataFrame(rows)


def nearest_rate_rows(rows: pd.DataFrame, rate: float) -> pd.DataFrame:
    """Per scheme (and backend) the row at the rate nearest ``rate``."""
    keys = ["scheme", "backend"] if "backend" in rows.columns else ["scheme"]
    with np.errstate(divide="ignore", invalid="ignore"):
        distance = np.abs(np.log(rows["filter_rate_hz"].to_numpy(dtype=float)) - np.log(rate))
    ranked = rows.assign(_distance=np.nan_to_num(distance, nan=np.inf)).sort_values("_distance")
    return ranked.groupby(keys, sort=True).head(1).drop(columns="_distance")


def varying_study_keys(keys: tuple[str, ...], studies: list[tuple[Any, ...]]) -> list[int]:
    """Indices of the study keys whose value differs between studies."""
    return [i for i in range(len(keys)) if len({values[i] for values in studies}) > 1]


def statistic(summary_row: pd.Series, metric: str) -> Statistic:
    """The :class:`Statistic` of ``metric`` stored in one row of :func:`summarize`."""
    return Statistic(
        int(summary_row[f"{metric}_n"]),
        float(summary_row[f"{metric}_mean"]),
        float(summary_row[f"{metric}_ci95"]),
    )
