"""Constant-curvature arc helpers shared by the navigation equations and the direct model.

A planar body that travels the distance d while its heading turns uniformly by Δθ from θ moves by

    Δp = d · sinc(Δθ/2) · (cos(θ + Δθ/2), sin(θ + Δθ/2)),     sinc(u) = sin(u)/u,

(the chord of the arc, along the mid heading), exact for constant speed and turn rate and
continuous as Δθ → 0 (straight line). The same factor turns a body-frame vector integral into the
world frame at constant turn rate: ∫ R(θ(t)) a dt = sinc(Δθ/2) · R(θ + Δθ/2) · a·Δt.
sinc and its derivative use a Taylor series for |u| < 0.1 (no 0/0, no cancellation).
"""

from __future__ import annotations

import numpy as np

#: |u| below which sinc and its derivative use their Taylor series.
SERIES_LIMIT = 0.1


def sinc(u: np.ndarray) -> np.ndarray:
    """sin(u)/u (unnormalised), 1 at u = 0."""
    u = np.asarray(u, dtype=np.float64)
    small = np.abs(u) < SERIES_LIMIT
    if not small.any():  # the same values as the np.where below, without the unused branch
        return np.sin(u) / u
    u2 = u * u
    series = 1.0 - u2 / 6.0 * (1.0 - u2 / 20.0 * (1.0 - u2 / 42.0 * (1.0 - u2 / 72.0)))
    if small.all():
        return series
    safe = np.where(small, 1.0, u)
    return np.where(small, series, np.sin(safe) / safe)


def sinc_derivative(u: np.ndarray) -> np.ndarray:
    """d sinc(u) / du = (u cos u − sin u) / u², 0 at u = 0."""
    u = np.asarray(u, dtype=np.float64)
    small = np.abs(u) < SERIES_LIMIT
    if not small.any():
        return (u * np.cos(u) - np.sin(u)) / (u * u)
    u2 = u * u
    # d/du of 1 − u²/3! + u⁴/5! − u⁶/7! + u⁸/9! − u¹⁰/11!
    series = u * (
        -1.0 / 3.0 + u2 * (1.0 / 30.0 + u2 * (-1.0 / 840.0 + u2 * (1.0 / 45360.0 - u2 / 3991680.0)))
    )
    if small.all():
        return series
    safe = np.where(small, 1.0, u)
    return np.where(small, series, (safe * np.cos(safe) - np.sin(safe)) / (safe * safe))


def _pair(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """(..., 2) array of two equally shaped (or broadcastable) components, written in place
    (the same values as ``np.stack(..., axis=-1)`` at a fraction of its per-call cost)."""
    shape = np.shape(first)
    if np.shape(second) != shape:
        shape = np.broadcast_shapes(shape, np.shape(second))
    out = np.empty((*shape, 2))
    out[..., 0] = first
    out[..., 1] = second
    return out


def rotate(angle: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """R(angle) · vector for vectors (..., 2) and angles (...)."""
    c, s = np.cos(angle), np.sin(angle)
    x, y = vector[..., 0], vector[..., 1]
    return _pair(c * x - s * y, s * x + c * y)


def perpendicular(vector: np.ndarray) -> np.ndarray:
    """J · vector, J = [[0, −1], [1, 0]] (d/dθ of R(θ)·w is J·R(θ)·w)."""
    return _pair(-vector[..., 1], vector[..., 0])


def unit(angle: np.ndarray) -> np.ndarray:
    """(cos, sin) of angles (...) → (..., 2)."""
    return _pair(np.cos(angle), np.sin(angle))


def arc_displacement(distance: np.ndarray, heading: np.ndarray, turn: np.ndarray) -> np.ndarray:
    """(..., 2) world displacement along the arc (see module doc)."""
    factor = np.asarray(distance) * sinc(0.5 * np.asarray(turn))
    return factor[..., None] * unit(np.asarray(heading) + 0.5 * np.asarray(turn))


def arc_displacement_jacobian(
    distance: np.ndarray, heading: np.ndarray, turn: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Partials (..., 2) of :func:`arc_displacement` wrt distance, heading and turn."""
    distance = np.asarray(distance)
    half = 0.5 * np.asarray(turn)
    direction = unit(np.asarray(heading) + half)
    s = sinc(half)
    d_distance = s[..., None] * direction
    d_heading = (distance * s)[..., None] * perpendicular(direction)
    d_turn = distance[..., None] * (
        0.5 * sinc_derivative(half)[..., None] * direction
        + 0.5 * s[..., None] * perpendicular(direction)
    )
    return d_distance, d_heading, d_turn
