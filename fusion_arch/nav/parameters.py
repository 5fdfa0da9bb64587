"""Sensor-parameter vectors: the ten correction parameters of docs/architecture.md §3 as (K, 10) arrays.

Every parameter is a calibration correction of a raw reading, ``corrected = (1 + s)·raw + b``;
the track width is ``b = (1 + s_track)·b_nominal`` and the compass has a bias only. The column
order is :data:`PARAMETER_NAMES`, the order of :data:`fusion_arch.log.SENSOR_PARAMETERS`
(paper symbols S_L, S_R, S_D, S_gz, B_gz, S_ax, B_ax, S_ay, B_ay, B_c; Nasir & Roth 2012 §2).

Units: scale factors are dimensionless; ``b_gyro`` rad/s, ``b_acc_x``/``b_acc_y`` m/s²,
``b_compass`` rad. A (K, 10) array holds one parameter vector per Monte Carlo run.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from fusion_arch.log import SENSOR_PARAMETERS

#: Column order of every (K, 10) parameter array.
PARAMETER_NAMES: tuple[str, ...] = tuple(SENSOR_PARAMETERS)
#: Number of sensor parameters (10).
N_PARAMETERS: int = len(PARAMETER_NAMES)
#: Parameter name -> column index.
PARAMETER_INDEX: dict[str, int] = {name: i for i, name in enumerate(PARAMETER_NAMES)}

S_LEFT, S_RIGHT, S_TRACK, S_GYRO, B_GYRO, S_ACC_X, B_ACC_X, S_ACC_Y, B_ACC_Y, B_COMPASS = range(
    N_PARAMETERS
)
#: Indices of the scale-factor parameters (they must stay above −1: 1 + s > 0).
SCALE_INDICES: tuple[int, ...] = (S_LEFT, S_RIGHT, S_TRACK, S_GYRO, S_ACC_X, S_ACC_Y)


def zero_parameters(runs: int) -> np.ndarray:
    """(K, 10) zeros: the nominal parameters (no correction)."""
    if int(runs) < 1:
        raise ValueError(f"runs must be a positive number of Monte Carlo runs, got {runs}")
    return np.zeros((int(runs), N_PARAMETERS))


def parameters_from_dict(
    values: Mapping[str, float | np.ndarray], runs: int, default: float = 0.0
) -> np.ndarray:
    """(K, 10) array from ``{name: scalar or (K,)}``; names not given take ``default``.

    Raises ValueError for an unknown name or a value that does not broadcast to (K,).
    """
    out = np.full((int(runs), N_PARAMETERS), float(default))
    for name, value in values.items():
        if name not in PARAMETER_INDEX:
            raise ValueError(
                f"unknown sensor parameter {name!r}; allowed: {', '.join(PARAMETER_NAMES)}"
            )
        arr = np.asarray(value, dtype=np.float64)
        if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] not in (1, out.shape[0])):
            raise ValueError(
                f"parameter {name!r}: expected a scalar or shape ({out.shape[0]},), got {arr.shape}"
            )
        out[:, PARAMETER_INDEX[name]] = arr
    return out


def parameters_to_dict(parameters: np.ndarray) -> dict[str, np.ndarray]:
    """``{name: (K,) array}`` from a (K, 10) parameter array (copies)."""
    p = check_parameters(parameters)
    return {name: p[:, i].copy() for i, name in enumerate(PARAMETER_NAMES)}


def check_parameters(parameters: np.ndarray, runs: int | None = None) -> np.ndarray:
    """Return ``parameters`` as float64 (K, 10), raising ValueError if shape or values are bad."""
    p = np.asarray(parameters, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != N_PARAMETERS:
        raise ValueError(
            f"sensor parameters must have shape (K, {N_PARAMETERS}) in the order "
            f"{PARAMETER_NAMES}, got {p.shape}"
        )
    if runs is not None and p.shape[0] != runs:
        raise ValueError(f"sensor parameters have {p.shape[0]} runs, expected K={runs}")
    # ndarray methods, not np.all / np.any: this runs several times per filter update
    if not np.isfinite(p).all():
        raise ValueError("sensor parameters must be finite")
    if (p[:, SCALE_INDICES] <= -1.0).any():
        raise ValueError("scale-factor parameters must be > -1 (the factor 1 + s must be positive)")
    return p
