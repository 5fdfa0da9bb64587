"""Physical bounds of the sensor-parameter estimates, and the projection that keeps them inside.

A Kalman filter fed readings its models do not describe (a skid steer's turns, a stuck wheel, a
log with a mislabelled topic) can move a calibration parameter anywhere: a gyro bias of 2 rad/s,
a wheel that reads a third of its speed. No sensor can have that error, and once a feedback filter
compensates its readings with it the navigation is wrong from then on. After every filter update
the one filtering loop (:class:`~fusion_arch.schemes.base.FilteringScheme`) therefore *projects*
each estimated parameter back onto its physical interval — the estimate-projection method for
inequality constraints (Simon & Chia, "Kalman filtering with state equality constraints", IEEE
Trans. Aerosp. Electron. Syst. 38(1), 2002; Simon, "Kalman filtering with state constraints: a
survey of linear and nonlinear algorithms", IET Control Theory Appl. 4(8), 2010, §2.4): with an
identity weight the projection of a box constraint on one coordinate is the clip of that
coordinate, the other states and the covariance are left as they are (the covariance stays that
of the unconstrained estimate, the conservative choice). Every clip is counted: one per parameter
and update, per run (``parameter_bound_hits`` in the results), since a filter pinned at a bound is
a filter whose models disagree with the log.

Bounds are in the correction form of docs/architecture.md §3 (``corrected = (1 + s)·raw + b``;
track width ``(1 + s_track)·b_nominal``), far outside any calibration error so that they never act
on a healthy estimate (with every simulated grade on the paper corridor the bounded and unbounded
estimates of every filtering scheme are bit-identical — ``tests/schemes/test_scheme_parameter_bounds.py``):

=============  ==================  ===========================================================
parameter      default             why
=============  ==================  ===========================================================
s_left/right   [−0.5, 1.0]         a wheel reading halved or doubled; wheel-radius errors are
                                   ~1 % (Borenstein & Feng, UMBmark, 1996)
s_track        [−0.5, 4.0]         a differential drive's contact lines are not closer than half
                                   the nominal track; a skid steer's effective track exceeds the
                                   geometric one, by up to ~2× in Mandow et al. (IROS 2007) —
                                   the bound allows 5×
s_gyro, s_acc  [−0.5, 0.5]         MEMS scale errors are ±1–3 % (MPU-6050 product spec: ±3 %)
b_gyro         [−0.5, 0.5] rad/s   ≈ ±29 °/s, beyond the MPU-6050's ±20 °/s initial zero-rate
                                   offset
b_acc_x/y      [−3.5, 3.5] m/s²    a 0.1 g offset plus gravity along a 15° slope, which the
                                   planar model leaves to this bias
b_compass      unbounded           an angle: mounting, declination and the map frame's offset
=============  ==================  ===========================================================

``filter.parameter_bounds.<name>=[low,high]`` (or ``null``: unbounded) changes one entry; a scale
factor keeps low > −1 (its factor 1 + s must stay positive, so it cannot be unbounded below).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from fusion_arch.nav.parameters import (
    N_PARAMETERS,
    PARAMETER_INDEX,
    PARAMETER_NAMES,
    SCALE_INDICES,
)

__all__ = ["DEFAULT_PARAMETER_BOUNDS", "ParameterBounds"]

#: name → (low, high) in correction form (module docstring); absent names are unbounded.
DEFAULT_PARAMETER_BOUNDS: dict[str, tuple[float, float]] = {
    "s_left": (-0.5, 1.0),
    "s_right": (-0.5, 1.0),
    "s_track": (-0.5, 4.0),
    "s_gyro": (-0.5, 0.5),
    "b_gyro": (-0.5, 0.5),
    "s_acc_x": (-0.5, 0.5),
    "b_acc_x": (-3.5, 3.5),
    "s_acc_y": (-0.5, 0.5),
    "b_acc_y": (-3.5, 3.5),
}


@dataclass(frozen=True, eq=False)
class ParameterBounds:
    """``lower`` and ``upper`` (10,) in :data:`PARAMETER_NAMES` order (±inf: unbounded)."""

    lower: np.ndarray
    upper: np.ndarray

    @classmethod
    def physical(cls) -> ParameterBounds:
        """The defaults of the module docstring."""
        return cls.from_mapping({})

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any] | None) -> ParameterBounds:
        """The defaults with the entries of ``values`` (name → [low, high] or None) replaced.

        Raises ValueError naming the entry for an unknown name, a value that is not two numbers,
        low ≥ high, or a scale factor without low > −1, and for ``values`` None (the whole
        ``filter.parameter_bounds=null``, which would not say which bounds to drop)."""
        if values is None:
            raise ValueError(
                "filter.parameter_bounds=null would not say which bounds to drop; allowed:"
                " filter.parameter_bounds.<name>=null for each bound to drop, or [low,high]"
            )
        lower = np.full(N_PARAMETERS, -np.inf)
        upper = np.full(N_PARAMETERS, np.inf)
        merged: dict[str, Any] = dict(DEFAULT_PARAMETER_BOUNDS)
        merged.update(dict(values))
        for name, value in merged.items():
            if name not in PARAMETER_INDEX:
                raise ValueError(
                    f"filter.parameter_bounds.{name}: unknown sensor parameter; allowed:"
                    f" {', '.join(PARAMETER_NAMES)}"
                )
            scale = PARAMETER_INDEX[name] in SCALE_INDICES
            if value is None and not scale:
                continue
            low, high = (-np.inf, np.inf) if value is None else _interval(name, value)
            if scale and not low > -1.0:
                raise ValueError(
                    f"filter.parameter_bounds.{name}: a scale factor needs low > -1 (its factor"
                    f" 1 + s must stay positive), got {value!r}; allowed: [low, high] with"
                    " -1 < low < high"
                )
            lower[PARAMETER_INDEX[name]], upper[PARAMETER_INDEX[name]] = low, high
        return cls(lower=lower, upper=upper)

    def interval(self, name: str) -> tuple[float, float]:
        """(low, high) of one parameter."""
        i = PARAMETER_INDEX[name]
        return float(self.lower[i]), float(self.upper[i])

    def outside(self, values: np.ndarray, indices: np.ndarray) -> np.ndarray:
        """(K, n) bool: the values (K, n) of the parameters ``indices`` (n,) lie outside."""
        return (values < self.lower[indices]) | (values > self.upper[indices])

    def project(self, values: np.ndarray, indices: np.ndarray) -> np.ndarray:
        """The values (K, n) of the parameters ``indices`` clipped onto their intervals."""
        return np.clip(values, self.lower[indices], self.upper[indices])


def _interval(name: str, value: Any) -> tuple[float, float]:
    pair = list(value) if isinstance(value, list | tuple) or hasattr(value, "__len__") else None
    numbers = (
        pair is not None
        and len(pair) == 2
        and all(
            isinstance(v, int | float) and not isinstance(v, bool) and not math.isnan(v)
            for v in pair
        )
    )
    if not numbers:
        raise ValueError(
            f"filter.parameter_bounds.{name} must be [low, high] (two numbers; inf allowed) or"
            f" null, got {value!r}"
        )
    low, high = float(pair[0]), float(pair[1])
    if not low < high:
        raise ValueError(f"filter.parameter_bounds.{name} needs low < high, got [{low}, {high}]")
    return low, high
