"""Validation of a composed job configuration before any work is done.

Every check raises :class:`~fusion_arch.errors.ConfigError` with one line that names the key, the
value given and what is allowed. :func:`check_config` covers the keys the runner reads itself
(``task``, ``mc``, ``filter``, ``output``, ``job``, ``debug``); the component groups
(``scenario``, ``sensors``, ``scheme``, ``gating``, ``dataset``, ``plausibility``, ``faults``,
``tuning``)
check their own values when they are built (:func:`fusion_arch.experiment.instantiate_components`,
still before any simulation), and :func:`check_filter_rate` checks the filter rate against the
sensor rates of the built sensor suite or of a loaded log.

Rules (also in the README's table of bad inputs):

* ``task``: ``compare``, ``simulate`` or ``identify``.
* ``mc.runs``: a whole number from 1 to :data:`MAX_RUNS` (``1.5``, ``abc``, ``true`` are refused,
  not rounded); ``mc.seed``: a whole number from 0 to 2**63 − 1; ``mc.first_run``: a whole
  number ≥ 0.
* ``filter.rate_hz``: a finite number of hertz from :data:`MIN_FILTER_RATE_HZ` to the navigation
  (encoder, else gyro) rate; for simulated sensors also a whole fraction of it (100 Hz sensors
  allow 1, 2, 4, 5, 10, 20, 25, 50, 100). ``filter.backend``: ``numpy`` or ``filterpy``;
  ``filter.sequential_update``, ``filter.compiled_loop``: booleans.
* ``output.trajectories``: null or ``tum`` (a log without truth or a reference gets its estimates alone);
  ``output.overwrite``: a boolean; ``output.dir`` / ``output.log`` / ``output.tuning``: null or a path.
* ``job.threads``: null (from the launcher's CPUs per job) or a whole number ≥ 1;
  ``job.memory_budget_gb``: null (a fraction of the machine's memory) or a positive number.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from fusion_arch.errors import ConfigError, one_line

__all__ = [
    "BACKENDS",
    "MAX_RUNS",
    "MIN_FILTER_RATE_HZ",
    "TASKS",
    "TRAJECTORY_FORMATS",
    "allowed_filter_rates",
    "check_config",
    "check_filter_rate",
    "check_writable_file",
    "check_writable_folder",
]

TASKS = ("compare", "simulate", "identify")
BACKENDS = ("numpy", "filterpy")
TRAJECTORY_FORMATS = ("tum",)
#: The largest number of Monte Carlo runs of one job (a typo guard: 1e9 runs would take years).
MAX_RUNS = 1_000_000
MAX_SEED = 2**63 - 1
#: The slowest filter the comparison is defined for [Hz].
MIN_FILTER_RATE_HZ = 1.0
_RATE_TOLERANCE = 1e-6


def _show(value: Any) -> str:
    return repr(value) if isinstance(value, str) else str(value)


def _select(cfg: DictConfig, key: str) -> Any:
    return OmegaConf.select(cfg, key, default=None, throw_on_missing=False)


def whole_number(key: str, value: Any, low: int, high: int, what: str) -> int:
    """``value`` as int if it is a whole number in [low, high] (bool and 1.5 refused)."""
    allowed = f"{key} must be a whole number of {what} from {low} to {high}"
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"{allowed}, got {_show(value)}")
    if not low <= value <= high:
        raise ConfigError(f"{allowed}, got {value}")
    return int(value)


def positive_number(key: str, value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{key} must be a positive number of {what}, got {_show(value)}")
    number = float(value)
    if not (math.isfinite(number) and number > 0):
        raise ConfigError(f"{key} must be a positive number of {what}, got {_show(value)}")
    return number


def boolean(key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(f"{key} must be true or false, got {_show(value)}")
    return value


def one_of(key: str, value: Any, allowed: Sequence[Any], nullable: bool = False) -> Any:
    if value is None and nullable:
        return None
    if value not in allowed:
        options = [*("null" for _ in range(int(nullable))), *map(str, allowed)]
        raise ConfigError(f"{key}={_show(value)} is not allowed; allowed: {', '.join(options)}")
    return value


def _path_or_null(key: str, value: Any) -> None:
    if value is not None and not isinstance(value, str):
        raise ConfigError(f"{key} must be a path or null, got {_show(value)}")


def check_config(cfg: DictConfig) -> None:
    """Types and ranges of the runner's own keys (module doc); raise ConfigError on the first."""
    one_of("task", _select(cfg, "task"), TASKS)
    whole_number("mc.runs", _select(cfg, "mc.runs"), 1, MAX_RUNS, "Monte Carlo runs")
    whole_number("mc.seed", _select(cfg, "mc.seed"), 0, MAX_SEED, "seed")
    if _select(cfg, "mc.first_run") is not None:
        whole_number("mc.first_run", _select(cfg, "mc.first_run"), 0, MAX_SEED, "a run index")
    if _select(cfg, "debug") is not None:
        boolean("debug", _select(cfg, "debug"))
    if _select(cfg, "task") == "compare":
        _check_filter_keys(cfg)
    _check_output(cfg)
    _check_job(cfg)


def _check_filter_keys(cfg: DictConfig) -> None:
    rate = _select(cfg, "filter.rate_hz")
    positive_number("filter.rate_hz", rate, "hertz")
    if float(rate) < MIN_FILTER_RATE_HZ:
        raise ConfigError(
            f"filter.rate_hz={_show(rate)} is below {MIN_FILTER_RATE_HZ:g} Hz; allowed:"
            f" {MIN_FILTER_RATE_HZ:g} Hz up to the sensor rate"
        )
    one_of("filter.backend", _select(cfg, "filter.backend"), BACKENDS)
    for key in ("filter.sequential_update", "filter.compiled_loop"):
        value = _select(cfg, key)
        if value is not None:
            boolean(key, value)


def _check_output(cfg: DictConfig) -> None:
    for key in ("output.dir", "output.log", "output.tuning"):
        _path_or_null(key, _select(cfg, key))
    one_of("output.trajectories", _select(cfg, "output.trajectories"), TRAJECTORY_FORMATS, True)
    overwrite = _select(cfg, "output.overwrite")
    if overwrite is not None:
        boolean("output.overwrite", overwrite)


def _check_job(cfg: DictConfig) -> None:
    threads = _select(cfg, "job.threads")
    if threads is not None:
        whole_number("job.threads", threads, 1, 4096, "threads")
    budget = _select(cfg, "job.memory_budget_gb")
    if budget is not None:
        positive_number("job.memory_budget_gb", budget, "gigabytes")


def allowed_filter_rates(nav_rate_hz: float) -> list[float] | None:
    """The whole fractions of an integral navigation rate from 1 Hz up; None if not integral."""
    rounded = round(nav_rate_hz)
    if rounded < 1 or abs(nav_rate_hz - rounded) > _RATE_TOLERANCE * nav_rate_hz:
        return None
    return [float(rounded // d) for d in range(rounded, 0, -1) if rounded % d == 0]


def check_filter_rate(rate_hz: float, nav_rate_hz: float, source: str, exact: bool) -> None:
    """``rate_hz`` must lie in [1 Hz, nav rate] and, if ``exact``, divide the nav rate.

    ``source`` names where the nav rate comes from (``sensors=mems_2012``, ``the log``);
    ``exact`` is True for simulated sensors with a nominal rate, False for recorded logs.
    """
    rate = float(rate_hz)
    text = f"{rate:g}"
    if rate > nav_rate_hz * (1 + _RATE_TOLERANCE):
        raise ConfigError(
            f"filter.rate_hz={text} exceeds the {nav_rate_hz:g} Hz navigation rate of {source};"
            f" allowed: {MIN_FILTER_RATE_HZ:g} Hz up to {nav_rate_hz:g} Hz"
        )
    if not exact:
        return
    allowed = allowed_filter_rates(nav_rate_hz)
    if allowed is None:
        return
    if not any(abs(rate - a) <= _RATE_TOLERANCE * a for a in allowed):
        raise ConfigError(
            f"filter.rate_hz={text} does not divide the {nav_rate_hz:g} Hz navigation rate of"
            f" {source} (each filter interval must hold a whole number of sensor samples);"
            f" allowed: {', '.join(f'{a:g}' for a in allowed)}"
        )


def check_writable_folder(key: str, folder: Path) -> None:
    """Create ``folder`` if needed and write (then remove) a probe file in it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".write-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        reason = exc.strerror or one_line(exc)
        raise ConfigError(
            f"{key}={folder} is not a writable folder ({reason}); allowed: a folder you can write"
        ) from exc


def check_writable_file(key: str, path: Path, overwrite: bool) -> None:
    """``path`` must not exist (unless ``overwrite``) and its folder must be writable."""
    if path.is_dir():
        raise ConfigError(f"{key}={path} is a folder; allowed: a file name")
    if path.exists() and not overwrite:
        raise ConfigError(
            f"{key}={path} exists; allowed: a new file name, or output.overwrite=true to replace it"
        )
    check_writable_folder(f"the folder of {key}", path.parent)
