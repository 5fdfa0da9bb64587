"""The Hydra application: ``fusion-arch`` (also ``python -m fusion_arch``).

Layout after lightning-hydra-template: :func:`instantiate_components` holds every
``hydra.utils.instantiate`` call of the project, :func:`run` is a plain function of a composed
config (tests call it through ``hydra.compose``), and :func:`main` is the thin entry point around
``@hydra.main``.

Errors: a :class:`~fusion_arch.errors.UserError` (bad configuration, bad log, a scheme that cannot
run on the log, a sweep folder holding another sweep) and Hydra's own composition errors become
one line ``fusion-arch: error: …`` and exit status 2; anything else is a bug and keeps its
traceback. ``debug=true`` (or ``FUSION_ARCH_DEBUG=1``) shows the traceback of user errors too.
In a sweep a failing job writes ``error.json`` into its folder and the sweep carries on; at the
end the sweep exits with status 1 and one line naming the failed jobs (:mod:`fusion_arch.sweep`).
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
import os
import socket
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import hydra
import numpy as np
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException, InstantiationException, MissingConfigException
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from fusion_arch.config_checks import (
    TASKS,
    check_config,
    check_filter_rate,
    check_writable_file,
    check_writable_folder,
)
from fusion_arch.errors import ConfigError, LogError, UserError, one_line
from fusion_arch.faults import FaultInjection
from fusion_arch.gating import CompassGate
from fusion_arch.job_resources import (
    MAIN_HOST_VARIABLE,
    MAIN_PID_VARIABLE,
    apply_threads,
    choose_threads,
    launcher_memory_bytes,
    parallel_jobs,
    watch_parent,
)
from fusion_arch.log import SensorLog, SensorLogError
from fusion_arch.memory import GIB, default_budget_bytes, estimated_bytes_per_run
from fusion_arch.metrics.alignment import ALIGN_METHODS
from fusion_arch.paths import CONFIG_PATH, register_resolvers
from fusion_arch.pipeline import JobOutput, clear_simulation_cache, compare_log, compare_simulated
from fusion_arch.plausibility import PlausibilityCheck
from fusion_arch.results import git_revision, package_versions, write_job
from fusion_arch.scenarios.base import Scenario
from fusion_arch.schemes.base import FilterSettings, Scheme
from fusion_arch.sensors.base import SensorSuite
from fusion_arch.simulation import simulate
from fusion_arch.sweep import SweepIncomplete, clear_job, config_hash, is_complete, write_error
from fusion_arch.tuning import Tuning, TuningChoice, save_tuning, tuning_document
from hydra_plugins.fusion_arch_sweeper import register as register_sweeper

__all__ = [
    "TASKS",
    "Components",
    "UserError",
    "instantiate_components",
    "instantiate_dataset",
    "instantiate_scheme",
    "main",
    "run",
]

register_resolvers()
if not OmegaConf.has_resolver("console_log_level"):  # conf/hydra/job_logging/fusion_arch.yaml
    OmegaConf.register_new_resolver(
        "console_log_level", lambda: "WARNING" if os.environ.get("CI") else "INFO"
    )
logger = logging.getLogger("fusion_arch")
PROG = "fusion-arch"
DEBUG_VARIABLE = "FUSION_ARCH_DEBUG"
#: Share of the memory a launcher allocates to a job (submitit's mem_gb) its runs may use.
LAUNCHER_MEMORY_FRACTION = 0.8


@dataclass(frozen=True)
class Components:
    scenario: Scenario
    sensors: SensorSuite
    gating: CompassGate
    filter_settings: FilterSettings
    scheme: Scheme | None
    #: a recorded log to estimate instead of a simulation: (name, loader taking no arguments)
    dataset: tuple[str, Callable[[], SensorLog]] | None = None
    plausibility: PlausibilityCheck = field(default_factory=PlausibilityCheck)
    faults: FaultInjection = field(default_factory=FaultInjection)
    #: where the filter's assumptions come from (conf/tuning) and what they resolved to
    tuning_choice: TuningChoice = field(default_factory=TuningChoice)
    tuning: Tuning | None = None
    #: ``tuning=identified`` on a simulation: the scheme of one run, identified from that run's
    #: own streams (each run is a log of its own robot); ``scheme`` is run 0's
    scheme_for_run: Callable[[SensorLog], Scheme] | None = None


def _config_error(group: str, exc: BaseException) -> ConfigError | None:
    """A ConfigError for a failed instantiation, or None if the failure is a bug.

    A constructor that rejects its arguments raises ValueError / TypeError (or a UserError);
    a target that does not exist is an ImportError. Anything else propagates with its traceback.
    """
    cause = exc.__cause__ if isinstance(exc, InstantiationException) else exc
    if cause is None or isinstance(cause, ValueError | TypeError | ImportError | UserError):
        return ConfigError(f"{group}: {one_line(cause or exc)}")
    return None


def _instantiate(group: str, node: Any, **kwargs: Any) -> Any:
    try:
        return hydra.utils.instantiate(node, **kwargs)
    except (InstantiationException, ValueError, TypeError) as exc:
        error = _config_error(group, exc)
        if error is None:
            raise
        raise error from exc


def instantiate_scheme(
    scheme_cfg: DictConfig,
    filter_settings: FilterSettings,
    gating: CompassGate,
    sensors: SensorSuite,
    tuning: Tuning | None = None,
) -> Scheme:
    """A scheme from its YAML plus the shared parts the runner injects: filter settings, the
    compass gate and the tuning (``conf/tuning``; None: matched to the sensor grade)."""
    factory = _instantiate("scheme", scheme_cfg, _partial_=True)
    if tuning is None:
        tuning = TuningChoice().resolve(sensors)
    try:
        scheme = factory(filter_settings=filter_settings, gating=gating, tuning=tuning)
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"scheme: {one_line(exc)}") from exc
    if not isinstance(scheme, Scheme):
        raise ConfigError(
            f"scheme._target_={scheme_cfg.get('_target_')} is not a fusion_arch Scheme"
        )
    return scheme


def instantiate_dataset(dataset_cfg: DictConfig) -> tuple[str, Callable[[], SensorLog]]:
    """(name, loader) of a ``conf/dataset`` entry; the loader reads the recorded log when called."""
    missing = sorted(OmegaConf.missing_keys(dataset_cfg))
    if missing:
        key = missing[0] if missing[0].startswith("dataset.") else f"dataset.{missing[0]}"
        raise ConfigError(f"{key} is required by this dataset; allowed: {key}=<value>")
    spec = OmegaConf.to_container(dataset_cfg, resolve=True)
    name = str(spec.pop("name", "dataset"))
    return name, _instantiate("dataset", spec, _partial_=True)


def instantiate_components(cfg: DictConfig) -> Components:
    """Build every configured object. The only place that calls ``hydra.utils.instantiate``."""
    scenario = _instantiate("scenario", cfg.scenario)
    sensors = _instantiate("sensors", cfg.sensors)
    gating = _instantiate("gating", cfg.gating)
    try:
        filter_settings = FilterSettings.from_config(**cfg.filter)
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"filter: {one_line(exc)}") from exc
    plausibility = (
        _instantiate("plausibility", cfg.plausibility, _convert_="all")
        if OmegaConf.select(cfg, "plausibility") is not None
        else PlausibilityCheck()
    )
    faults = (
        _instantiate("faults", cfg.faults, _convert_="all")
        if OmegaConf.select(cfg, "faults") is not None
        else FaultInjection()
    )
    tuning_cfg = OmegaConf.select(cfg, "tuning")
    missing = sorted(OmegaConf.missing_keys(tuning_cfg)) if tuning_cfg is not None else []
    if missing:
        raise ConfigError(
            f"tuning.{missing[0]} is required by this tuning; allowed: tuning.{missing[0]}=<value>"
        )
    choice = (
        _instantiate("tuning", cfg.tuning, _convert_="all")
        if OmegaConf.select(cfg, "tuning") is not None
        else TuningChoice()
    )
    if not isinstance(choice, TuningChoice):
        raise ConfigError(f"tuning._target_={cfg.tuning.get('_target_')} is not a TuningChoice")
    dataset = None
    if OmegaConf.select(cfg, "dataset") is not None:
        dataset = instantiate_dataset(cfg.dataset)
    tuning = None
    if choice.needs_log and dataset is not None and cfg.task == "compare":
        dataset = (dataset[0], functools.cache(dataset[1]))  # read once: identify, then compare
        log = faults.apply(_read_dataset(*dataset))
        tuning = _resolve_tuning(choice, sensors, log)
    elif not choice.needs_log:
        tuning = _resolve_tuning(choice, sensors, None)
    elif cfg.task == "compare":
        tuning = _resolve_tuning(choice, sensors, _identification_log(cfg, scenario, sensors))
    scheme = None
    scheme_for_run = None
    if OmegaConf.select(cfg, "scheme") is not None and tuning is not None:
        scheme = instantiate_scheme(cfg.scheme, filter_settings, gating, sensors, tuning)
        if choice.needs_log and dataset is None:

            def scheme_for_run(log: SensorLog) -> Scheme:
                own = _resolve_tuning(choice, sensors, _as_recorded(log))
                return instantiate_scheme(cfg.scheme, filter_settings, gating, sensors, own)

    return Components(
        scenario,
        sensors,
        gating,
        filter_settings,
        scheme,
        dataset,
        plausibility,
        faults,
        choice,
        tuning,
        scheme_for_run,
    )


def _identification_log(cfg: DictConfig, scenario: Scenario, sensors: SensorSuite) -> SensorLog:
    """``tuning=identified`` on a simulation: run 0 as a user would have recorded it (the
    components' scheme and tuning; the job identifies every run from itself, ``scheme_for_run``)."""
    clear_simulation_cache()  # such a job keeps no simulation: free the previous job's
    return _as_recorded(simulate(scenario, sensors, runs=[0], seed=int(cfg.mc.seed)))


def _as_recorded(log: SensorLog) -> SensorLog:
    """A simulated run as a user's recording: its sensor streams, no truth, no reference."""
    return replace(log.without_truth(), reference=None)


def _resolve_tuning(choice: TuningChoice, sensors: SensorSuite, log: SensorLog | None) -> Tuning:
    try:
        return choice.resolve(sensors, log)
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"tuning: {one_line(exc)}") from exc


def load_sensorlog(path: str) -> SensorLog:
    """A saved SensorLog (``dataset=sensorlog dataset.path=…``); LogError if it is not one."""
    try:
        return SensorLog.load(Path(path).expanduser())
    except SensorLogError:
        raise
    except ValueError as exc:  # numpy refuses the archive (object arrays need pickles)
        raise LogError(f"{path}: not a fusion_arch SensorLog ({one_line(exc)})") from exc


def _output_path(cfg: DictConfig, key: str) -> Path | None:
    value = OmegaConf.select(cfg, f"output.{key}")
    if value in (None, ""):
        return None
    path = Path(str(value)).expanduser()
    if not path.is_absolute() and HydraConfig.initialized():
        path = Path(HydraConfig.get().runtime.output_dir) / path
    return path


def progress(message: str) -> None:
    """One line of progress: the job's log file always, stderr unless CI is set."""
    logger.info(message)


def _job_dir(cfg: DictConfig) -> Path | None:
    value = OmegaConf.select(cfg, "output.dir")
    if value not in (None, ""):
        return Path(str(value)).expanduser()
    if HydraConfig.initialized():
        return Path(HydraConfig.get().runtime.output_dir)
    return None


def _hydra_cfg() -> DictConfig | None:
    return HydraConfig.get() if HydraConfig.initialized() else None


def _in_sweep() -> bool:
    hydra_cfg = _hydra_cfg()
    return hydra_cfg is not None and hydra_cfg.mode == RunMode.MULTIRUN


def _job_info() -> dict[str, Any]:
    hydra_cfg = _hydra_cfg()
    if hydra_cfg is None:
        return {"num": None, "overrides": []}
    return {
        "num": int(hydra_cfg.job.num) if hydra_cfg.mode == RunMode.MULTIRUN else None,
        "overrides": [str(o) for o in hydra_cfg.overrides.task],
        "sweep_dir": str(hydra_cfg.sweep.dir) if hydra_cfg.mode == RunMode.MULTIRUN else None,
    }


def _budget_bytes(cfg: DictConfig) -> int:
    budget = OmegaConf.select(cfg, "job.memory_budget_gb")
    if budget is not None:
        return int(float(budget) * GIB)
    allocated = launcher_memory_bytes(_hydra_cfg())
    if allocated is not None:
        return int(LAUNCHER_MEMORY_FRACTION * allocated)
    return default_budget_bytes(parallel_jobs(_hydra_cfg()))


def _check_rate_for_sensors(cfg: DictConfig, components: Components) -> None:
    models = components.sensors.sensors
    nav = models.get("encoders") or models.get("gyro")
    if nav is None:
        return
    name = "encoders" if "encoders" in models else "gyro"
    check_filter_rate(
        float(cfg.filter.rate_hz),
        float(nav.rate_hz),
        f"sensors={components.sensors.name} ({name})",
        exact=True,
    )


def _check_rate_for_log(cfg: DictConfig, log: SensorLog) -> None:
    for stream in ("encoders", "gyro"):
        if log.has(stream):
            s = log.streams[stream]
            rate = s.attrs.get("rate_hz")
            if rate is None:
                rate = (s.t.size - 1) / (s.t[-1] - s.t[0]) if s.t.size > 1 else np.inf
            check_filter_rate(float(cfg.filter.rate_hz), float(rate), f"the log ({stream})", False)
            return


def _load_dataset(components: Components) -> SensorLog:
    assert components.dataset is not None
    return _read_dataset(*components.dataset)


def _read_dataset(name: str, load: Callable[[], SensorLog]) -> SensorLog:
    try:
        return load()
    except OSError as exc:
        raise LogError(f"dataset {name!r}: {one_line(exc)}") from exc
    except Exception as exc:
        if _is_bag_reader_error(exc):  # rosbags: the file is not a readable bag
            raise LogError(f"dataset {name!r}: {one_line(exc)}") from exc
        raise


def _is_bag_reader_error(exc: BaseException) -> bool:
    try:
        from rosbags.highlevel import AnyReaderError
    except ImportError:  # pragma: no cover - rosbags is a dependency
        return False
    return isinstance(exc, AnyReaderError)


def run(cfg: DictConfig) -> dict[str, Any]:
    """Run one job of a composed config; return what it produced (written as in results.py)."""
    check_config(cfg)
    if cfg.task != "compare" or OmegaConf.select(cfg, "dataset") is not None:
        clear_simulation_cache()  # only a simulated compare job reuses the previous simulation
    components = instantiate_components(cfg)
    if cfg.task == "simulate":
        return _simulate_task(cfg, components)
    if cfg.task == "identify":
        return _identify_task(cfg, components)
    return _compare(cfg, components)


def _identify_task(cfg: DictConfig, components: Components) -> dict[str, Any]:
    """Identify the noise of a recorded log and write it as an editable tuning YAML."""
    from fusion_arch.identification import identify_tuning

    if components.dataset is None:
        raise ConfigError(
            "task=identify estimates the noise of a recorded log; allowed: dataset=<a"
            " conf/dataset entry> (dataset=sensorlog dataset.path=… for a saved simulation)"
        )
    path = _output_path(cfg, "tuning")
    if path is None:
        raise ConfigError("task=identify writes output.tuning; allowed: output.tuning=<file.yaml>")
    check_writable_file("output.tuning", path, bool(cfg.output.get("overwrite", False)))
    log = components.faults.apply(_load_dataset(components))
    choice = components.tuning_choice
    try:
        settings = choice.settings() if choice.kind == "identified" else None
        result = identify_tuning(log, settings, name=f"identified:{components.dataset[0]}")
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"tuning: {one_line(exc)}") from exc
    provenance = {
        "dataset": components.dataset[0],
        "figures": {k: float(v) for k, v in result.figures.items()},
        "methods": dict(result.notes),
        "git_revision": git_revision(),
    }
    save_tuning(result.tuning, path, provenance)
    return {"task": "identify", "identification": result, "tuning_path": path}


def _simulate_task(cfg: DictConfig, components: Components) -> dict[str, Any]:
    path = _output_path(cfg, "log")
    if path is not None:
        check_writable_file("output.log", path, bool(cfg.output.get("overwrite", False)))
    if components.dataset is not None:
        log = _load_dataset(components)
    else:
        truth = components.scenario.generate_truth()
        _check_log_fits(cfg, components, float(truth.t[-1] - truth.t[0]))
        first = int(OmegaConf.select(cfg, "mc.first_run", default=0) or 0)
        log = simulate(
            components.scenario,
            components.sensors,
            list(range(first, first + int(cfg.mc.runs))),
            int(cfg.mc.seed),
            truth=truth,
        )
    log = components.faults.apply(log)
    if path is not None:
        log.save(path)
    return {"task": "simulate", "log": log, "log_path": path}


def _check_log_fits(cfg: DictConfig, components: Components, duration_s: float) -> None:
    """task=simulate keeps the whole log in memory: refuse one beyond the memory budget."""
    models = components.sensors.sensors.values()
    values = sum(float(m.rate_hz) * duration_s * m.dimension for m in models)
    needed = int(cfg.mc.runs) * estimated_bytes_per_run(0, 0, int(values))
    budget = _budget_bytes(cfg)
    if needed > budget:
        raise ConfigError(
            f"mc.runs={int(cfg.mc.runs)} needs about {needed / GIB:.1f} GiB for one saved log,"
            f" more than the memory budget of {budget / GIB:.1f} GiB; allowed: fewer runs, or a"
            " larger job.memory_budget_gb"
        )


def _sensors_key(components: Components, log: SensorLog | None = None) -> str:
    """The results' ``sensors`` key: the simulated grade; for a loaded log the grade its meta
    names (a saved simulation) or ``recorded`` (no grade drew its readings), unless its tuning is
    matched to a grade — then that grade, which is all the filter assumes about the sensors."""
    if components.dataset is None or components.tuning_choice.kind == "matched":
        return components.sensors.name
    drawn_by = log.meta.get("sensors") if log is not None else None
    return str(drawn_by) if drawn_by else "recorded"


def _keys(cfg: DictConfig, components: Components) -> dict[str, Any]:
    scheme = components.scheme
    assert scheme is not None
    return {
        "scheme": scheme.name,
        "scenario": components.dataset[0] if components.dataset else components.scenario.name,
        "sensors": _sensors_key(components),
        "gating": components.gating.name,
        "filter_rate_hz": float(components.filter_settings.rate_hz),
        "backend": components.filter_settings.backend.name,
        "faults": components.faults.name,
        "plausibility": components.plausibility.name,
        "tuning": components.tuning_choice.label,
        "seed": int(cfg.mc.seed),
    }


def _simulation_key(cfg: DictConfig) -> str:
    """What determines a job's simulated log (fusion_arch.pipeline): the scenario, sensor grade,
    faults and plausibility configs, seed, runs and first run — not the scheme, rate or tuning."""
    parts = {
        group: OmegaConf.to_container(node, resolve=True)
        if isinstance(node := OmegaConf.select(cfg, group), DictConfig)
        else node
        for group in ("scenario", "sensors", "faults", "plausibility")
    }
    parts["mc"] = [
        int(cfg.mc.seed),
        int(cfg.mc.runs),
        int(OmegaConf.select(cfg, "mc.first_run", default=0) or 0),
    ]
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()


def _label(keys: dict[str, Any]) -> str:
    """``scheme @ rate Hz on scenario/sensors``, the job's name in its progress lines."""
    return (
        f"{keys['scheme']} @ {keys['filter_rate_hz']:g} Hz on {keys['scenario']}/{keys['sensors']}"
    )


def _compare(cfg: DictConfig, components: Components) -> dict[str, Any]:
    started = time.perf_counter()
    if components.scheme is None:
        raise ConfigError(
            "task=compare needs a scheme; allowed: scheme=<one of conf/scheme/*.yaml>"
        )
    out_dir = _job_dir(cfg)
    if out_dir is not None:
        check_writable_folder("output.dir" if cfg.output.get("dir") else "the job folder", out_dir)
    hashed = config_hash(cfg)
    if out_dir is not None and _in_sweep():
        if is_complete(out_dir, hashed, int(cfg.mc.runs)):
            progress(f"job {_job_info()['num']}: complete in {out_dir}, skipped")
            return {"task": "compare", "skipped": True, "results": None, "written": []}
        clear_job(out_dir)
    threads = choose_threads(OmegaConf.select(cfg, "job.threads"), _hydra_cfg())
    blas = apply_threads(threads.threads)
    keys = _keys(cfg, components)
    label = _label(keys)
    tum_dir = out_dir if OmegaConf.select(cfg, "output.trajectories") == "tum" else None
    if components.dataset is not None:
        log = _load_dataset(components)
        keys["sensors"] = _sensors_key(components, log)
        label = _label(keys)
        _check_rate_for_log(cfg, log)
        align = _align_setting(cfg, log.truth is not None)
        progress(f"{label}: {log.runs} run(s) of the recorded log")
        output = compare_log(
            log,
            components.scheme,
            keys,
            faults=components.faults,
            plausibility=components.plausibility,
            tum_dir=tum_dir,
            align=align,
        )
    else:
        _check_rate_for_sensors(cfg, components)
        against = _against_setting(cfg, components)
        align = _align_setting(cfg, has_truth=against == "truth")
        progress(f"{label}: {int(cfg.mc.runs)} Monte Carlo run(s)")
        output = compare_simulated(
            components.scenario,
            components.sensors,
            components.scheme,
            keys,
            runs=int(cfg.mc.runs),
            seed=int(cfg.mc.seed),
            budget_bytes=_budget_bytes(cfg),
            first_run=int(OmegaConf.select(cfg, "mc.first_run", default=0) or 0),
            faults=components.faults,
            plausibility=components.plausibility,
            tum_dir=tum_dir,
            progress=progress,
            against=against,
            align=align,
            scheme_for_run=components.scheme_for_run,
            simulation_key=_simulation_key(cfg),
        )
    for note in output.notes:
        progress(f"{label}: {note}")
    written = _write(cfg, out_dir, output, hashed, threads.source, blas, started, components.tuning)
    table = output.table
    progress(f"{label}: mean final error {table['final_err_m'].mean():.3f} m; wrote {out_dir}")
    warn_divergence(label, table)
    return {
        "task": "compare",
        "results": table,
        "estimate": output.estimate,
        "log": output.log,
        "written": written,
        "alignment": output.alignment,
    }


def warn_divergence(label: str, table: Any) -> None:
    """A warning (stderr and the job's log, also under CI) when runs are flagged diverged: the
    estimate of a diverged run is not a filter's estimate (``fusion_arch.metrics.divergence``)."""
    if "diverged" not in table or not table["diverged"].astype(bool).any():
        return
    flagged = table[table["diverged"].astype(bool)]
    reasons = sorted({r for text in flagged["diverged_reason"] for r in str(text).split("; ") if r})
    logger.warning(
        f"{label}: {len(flagged)} of {len(table)} run(s) diverged"
        f" ({'; '.join(reasons) or 'no reason recorded'}); their estimates are not usable"
    )


#: ``metrics.against``: what a simulation is scored against
AGAINST_CHOICES = ("truth", "reference")


def _against_setting(cfg: DictConfig, components: Components) -> str:
    """``metrics.against``, checked: ``reference`` needs a grade with a reference sensor."""
    against = str(OmegaConf.select(cfg, "metrics.against", default="truth"))
    if against not in AGAINST_CHOICES:
        raise ConfigError(
            f"metrics.against must be one of {', '.join(AGAINST_CHOICES)}, got {against!r}"
        )
    if against == "reference" and components.sensors.reference is None:
        raise ConfigError(
            f"metrics.against=reference needs a sensor grade with a reference sensor;"
            f" sensors={components.sensors.name} has none (sensors.reference), e.g."
            " sensors=ugv_wheel_controller_ahrs"
        )
    return against


def _align_setting(cfg: DictConfig, has_truth: bool) -> str:
    """``metrics.align``, checked: one of ALIGN_METHODS; simulated truth is never aligned."""
    align = str(OmegaConf.select(cfg, "metrics.align", default="auto"))
    if align not in ALIGN_METHODS:
        raise ConfigError(f"metrics.align must be one of {', '.join(ALIGN_METHODS)}, got {align!r}")
    if has_truth and align not in ("auto", "none"):
        raise ConfigError(
            f"metrics.align={align} applies to scoring against a reference; simulated truth is"
            " in the estimate's own frame (use metrics.align=auto or none)"
        )
    return align


def _write(
    cfg: DictConfig,
    out_dir: Path | None,
    output: JobOutput,
    hashed: str,
    thread_source: str,
    blas: dict[str, Any],
    started: float,
    tuning: Tuning | None = None,
) -> list[Path]:
    if out_dir is None:
        return []
    extra: dict[str, Any] = {}
    if (
        tuning is not None
    ):  # what the filter assumed (the tuning file format, fusion_arch/tuning.py)
        extra["tuning"] = tuning_document(tuning)
    if output.estimate is not None and output.log is not None and output.log.truth is None:
        # a recorded log: the estimate's last pose per run, x [m], y [m], θ [rad] in the log's
        # odometry frame (to compare with another estimator's final pose on the same log)
        extra["final_pose"] = output.estimate.pose[:, -1, :].tolist()
    meta = {
        **extra,
        "config": OmegaConf.to_container(cfg, resolve=True),
        "config_hash": hashed,
        "job": _job_info(),
        "versions": package_versions(),
        "git_revision": git_revision(),
        "runs": len(output.table),
        "threads": {**blas, "source": thread_source},
        "memory": output.memory,
        "notes": output.notes,
        "alignment": output.alignment,
        "timings": {**output.timings, "total_s": time.perf_counter() - started},
    }
    return [
        *output.tum_files,
        *write_job(out_dir, output.table, meta, output.series, extra_files=output.tum_files),
    ]


def report(result: dict[str, Any]) -> None:
    """Print what a job produced."""
    if result["task"] == "identify":
        for key, value in result["identification"].figures.items():
            print(f"{key}: {value:.6g}")
        print(f"saved: {result['tuning_path']}")
        return
    if result["task"] == "simulate":
        print(result["log"].summary())
        if result.get("log_path") is not None:
            print(f"saved: {result['log_path']}")
        return
    if result.get("skipped"):
        return
    table = result["results"]
    row = table.iloc[0]
    if not np.isfinite(table["final_err_m"]).any():
        print(
            f"{row['scheme']} on {row['scenario']} ({len(table)} run(s)): estimated; the log has"
            " neither truth nor a reference to score against (see the job folder's results)"
        )
        return
    alignment = result.get("alignment") or {}
    aligned = (
        f" ({alignment['method']}-aligned)" if alignment.get("method") not in (None, "none") else ""
    )
    print(
        f"{row['scheme']} on {row['scenario']} ({row['sensors']}, gating {row['gating']},"
        f" {row['filter_rate_hz']:g} Hz, {len(table)} runs): final error"
        f" {table['final_err_m'].mean():.3f} m (along {table['final_err_along_m'].mean():+.3f} m,"
        f" cross {table['final_err_cross_m'].mean():+.3f} m), ATE {table['ate_rmse_m'].mean():.3f} m"
        f"{aligned}"
    )


def _debug(cfg: DictConfig | None = None) -> bool:
    if os.environ.get(DEBUG_VARIABLE, "") not in ("", "0"):
        return True
    if cfg is not None:
        return OmegaConf.select(cfg, "debug", default=False) is True
    return any(a.lstrip("+") in ("debug=true", "debug=True") for a in sys.argv[1:])


@hydra.main(version_base="1.3", config_path=CONFIG_PATH, config_name="config")
def _hydra_entry(cfg: DictConfig) -> None:
    """One job. In a sweep a failure is recorded in the job's folder and the sweep carries on."""
    watch_parent()
    try:
        result = run(cfg)
    except Exception as exc:
        _record_failure(cfg, exc)
        if _in_sweep():
            return
        if isinstance(exc, UserError | OmegaConfBaseException) and not _debug(cfg):
            print(f"{PROG}: error: {one_line(exc)}", file=sys.stderr)
            sys.exit(2)
        raise
    report(result)


def _record_failure(cfg: DictConfig, exc: Exception) -> None:
    """In a sweep: error.json in the job's folder and one line on the console.

    A single job (not a sweep) leaves its folder as it was: its error is the command's one line,
    and a folder holding an earlier complete job must not be touched.
    """
    if not _in_sweep():
        return
    out_dir = _job_dir(cfg)
    hashed = None
    try:
        hashed = config_hash(cfg)
    except Exception:  # an unresolvable config: the marker says so without a hash
        hashed = None
    if out_dir is not None:
        try:
            write_error(out_dir, exc, _job_info(), hashed)
        except OSError:
            out_dir = None  # an unwritable job folder: the console line is all there is
    where = f" (details in {out_dir / 'error.json'})" if out_dir is not None else ""
    num = _job_info()["num"]
    if isinstance(exc, UserError):
        logger.error(f"job {num} failed: {one_line(exc)}{where}")
    else:
        logger.error(f"job {num} failed with a bug: {type(exc).__name__}: {one_line(exc)}{where}")
    if _debug(cfg) or not isinstance(exc, UserError):
        logger.exception("traceback of job %s", num, exc_info=exc)


def _composition_message(exc: BaseException) -> str:
    if isinstance(exc, MissingConfigException) and exc.missing_cfg_file and exc.options:
        group, _, option = str(exc.missing_cfg_file).rpartition("/")
        if group:
            return (
                f"{group}={option} is not an option of {group}; allowed: {', '.join(exc.options)}"
            )
    return one_line(exc)


def main() -> None:
    """Console entry point ``fusion-arch``: user errors are one line and exit status 2."""
    if MAIN_PID_VARIABLE not in os.environ:
        os.environ[MAIN_PID_VARIABLE] = str(os.getpid())
        os.environ[MAIN_HOST_VARIABLE] = socket.gethostname()
    os.environ["HYDRA_FULL_ERROR"] = "1"  # Hydra re-raises; this function reports
    register_sweeper()  # an editable install hides it from Hydra's plugin scan
    try:
        _hydra_entry()
    except SweepIncomplete as exc:
        print(f"{PROG}: error: {one_line(exc)}", file=sys.stderr)
        sys.exit(1)
    except (UserError, HydraException, OmegaConfBaseException) as exc:
        if _debug():
            raise
        cause = exc.__cause__ if isinstance(exc, HydraException) else None
        message = _composition_message(exc)
        if isinstance(cause, UserError):
            message = one_line(cause)
        print(f"{PROG}: error: {message}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
