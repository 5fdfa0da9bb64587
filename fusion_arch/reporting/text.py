"""Number and label formatting shared by the report's tables, findings and figures."""

from __future__ import annotations

import math
from typing import Any

from fusion_arch.metrics.registry import METRICS
from fusion_arch.reporting.aggregate import Statistic

__all__ = [
    "METRIC_LABELS",
    "format_ci",
    "format_mean_ci",
    "format_number",
    "format_rate",
    "study_label",
]

#: Human-readable name and unit of each summary metric (from the metric registry).
METRIC_LABELS: dict[str, tuple[str, str]] = {
    **{m.name: (m.label, m.unit) for m in METRICS},
    "diverged_fraction": ("diverged", "fraction of runs"),
}


def format_number(value: Any, digits: int = 3) -> str:
    """``digits`` significant digits; plain notation from 1e-3 to 1e5, else ``1.23e6``."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(number):
        return "n/a"
    if number == 0:
        return "0"
    magnitude = abs(number)
    if 10 ** (digits - 1) <= magnitude < 1e5:
        return f"{number:.0f}"
    if 1e-3 <= magnitude < 1e5:
        return f"{number:.{digits}g}"
    mantissa, exponent = f"{number:.{digits - 1}e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def format_rate(rate_hz: float) -> str:
    """A filter rate in hertz without a trailing ``.0``: ``10 Hz``, ``2.5 Hz``."""
    return f"{format_number(rate_hz, 4)} Hz"


def format_mean_ci(stat: Statistic, scale: float = 1.0) -> str:
    """Table cell ``mean ± half-width`` (just the mean when there is no interval)."""
    if stat.n == 0:
        return "n/a"
    mean = format_number(stat.mean * scale)
    if not stat.has_interval:
        return mean
    return f"{mean} ± {format_number(stat.half_width * scale, 2)}"


def format_ci(stat: Statistic, unit: str = "", scale: float = 1.0) -> str:
    """Prose ``0.049 m (95 % CI 0.037–0.061 m)``; ``(one run, no CI)`` without an interval."""
    suffix = f" {unit}" if unit else ""
    if stat.n == 0:
        return "n/a"
    mean = format_number(stat.mean * scale)
    if not stat.has_interval:
        return f"{mean}{suffix} (n = {stat.n}, no CI)"
    if stat.half_width == 0:
        return f"{mean}{suffix} (the same in all {stat.n} runs)"
    low, high = format_number(stat.low * scale), format_number(stat.high * scale)
    return f"{mean}{suffix} (95 % CI {low} to {high}{suffix})"


def study_label(keys: tuple[str, ...], values: tuple[Any, ...]) -> str:
    """``scenario paper_corridor, sensors mems_2012, gating field_strength``."""
    return ", ".join(f"{k} {v}" for k, v in zip(keys, values, strict=True))
