r"""Model base classes: state layouts with named slices, and measurement rows with their maths.

After Stone Soup's split of transition and measurement models (D. Last et al., "Stone Soup: an
open-source tracking framework", 2017–): a model owns its maths, the filter kernels only combine
what models give them.

**Measurement rows.** A measurement model turns what a scheme knows at a filter update (its
:class:`BlockContext`) into a group of scalar rows for the batched update (K runs, m rows, n
states)::

    y = z − h(x̂)          innovation (K, m), angles already wrapped to (−π, π]
    H = ∂h/∂x at x̂        (K, m, n)
    R = diag(r)            r (K, m): the rows' noise variances (independent rows)

so the kernels' extended-Kalman update sees ``z = y`` and ``h = 0`` (``fusion_arch.filters``).
Rows that carry no data in a run (sensor missing, sample rejected) are zero in y and H and marked
invalid; they change nothing (their gain is zero). A model also *names* its rows, so the compass
gate (:mod:`fusion_arch.filters.gating`) works on any model's rows by name, and states *where*
its Jacobian is evaluated: at quantities that do not contain the noise of the measurement being
processed (E[H z] = 0; Bar-Shalom, Li & Kirubarajan 2001 §10.3 on the linearisation point of an
EKF).

**State layouts.** A scheme's filter state is a :class:`StateLayout`: the component names in
order and named groups of them (``pose``, ``parameters``, …), so no code slices a state by bare
numbers.
"""

from __future__ import annotations

import abc
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from fusion_arch.filters.base import diagonal_covariance

__all__ = [
    "POSE_MEASUREMENTS",
    "BlockContext",
    "MeasurementModel",
    "MeasurementRows",
    "PoseQuery",
    "StateLayout",
    "register_pose_measurement",
]


@dataclass(frozen=True)
class StateLayout:
    """Names of a filter state's components, in order, and named groups of them.

    ``groups`` maps a group name to the component names it holds (in state order), e.g.
    ``{"pose": ("x", "y", "theta"), "parameters": (...)}``. :meth:`indices` gives the columns of
    any names, :meth:`group` those of a group.
    """

    names: tuple[str, ...]
    groups: Mapping[str, tuple[str, ...]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"state component names must be distinct, got {self.names}")
        for group, members in self.groups.items():
            unknown = [m for m in members if m not in self.names]
            if unknown:
                raise ValueError(f"state group {group!r} names unknown components {unknown}")

    @property
    def size(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return self.names.index(name)

    def indices(self, names: Sequence[str]) -> np.ndarray:
        return np.array([self.names.index(n) for n in names], dtype=np.intp)

    def group(self, name: str) -> np.ndarray:
        """Columns of the named group (empty if the layout has no such group)."""
        return self.indices(self.groups.get(name, ()))

    def has(self, name: str) -> bool:
        return name in self.names


#: [m/s] per-sample speed noise assumed for a wheel that reads exactly zero on every step of a
#: block: a robot standing still. A wheel controller reports exactly 0 for a motionless wheel
#: (no count changes) whatever its noise while moving, so the white part of its noise does not
#: apply; what is left is vibration of a robot at rest with its motors holding (≈ 0.1 mm/s,
#: an assumption). Readings that are never exactly 0 (white noise while still) are unaffected.
STANDSTILL_SPEED_STD_M_PER_S = 1e-4


def wheels_still(block: Any) -> np.ndarray:
    """(K,) bool: every available wheel reading of the block is exactly zero on every step (and
    the block has one) — the robot stands still (the zero-velocity / zero-rate update of inertial
    navigation, Groves 2013, *Principles of GNSS, Inertial, and Multisensor Integrated
    Navigation Systems*, 2nd ed., §15.3)."""
    available = block.encoder_available
    zero = (block.encoder_left == 0.0) & (block.encoder_right == 0.0)
    return np.all(zero | ~available, axis=1) & np.any(available, axis=1)


def standstill_white_variance(white_std: float) -> float:
    """[m²/s²] the white per-sample wheel-speed variance of a block standing still
    (:data:`STANDSTILL_SPEED_STD_M_PER_S`, or ``white_std`` if smaller)."""
    return min(float(white_std), STANDSTILL_SPEED_STD_M_PER_S) ** 2


def white_speed_variance(white_std: float, still: np.ndarray) -> np.ndarray:
    """(K,) [m²/s²] the white per-sample wheel-speed variance, at the standstill figure where
    the block stands still (:data:`STANDSTILL_SPEED_STD_M_PER_S`)."""
    return np.where(still, standstill_white_variance(white_std), float(white_std) ** 2)


def speed_sample_variance(speed_std: float, white_std: float, block: Any) -> np.ndarray:
    """(K,) [m²/s²] one wheel's per-sample speed variance over ``block``: the tick part
    (``speed_std``² − ``white_std``²) plus the white part, at its standstill figure where the
    block stands still (:func:`wheels_still`)."""
    per_sample = speed_std**2 - white_std**2
    return per_sample + white_speed_variance(white_std, wheels_still(block))


@dataclass(frozen=True)
class MeasurementRows:
    """A group of scalar measurement rows of one update (see the module docstring).

    ``innovation`` (K, m) z − h(x̂); ``jacobian`` (K, m, n); ``variance`` (K, m); ``valid``
    (K, m) bool; ``names`` (m,); ``sample`` (m,) the index, among the block's samples of the
    row's stream, of the reading behind each row (−1 where rows are not tied to one sample;
    the compass gate uses it to find the magnetometer decision of each compass row).
    """

    innovation: np.ndarray
    jacobian: np.ndarray
    variance: np.ndarray
    valid: np.ndarray
    names: tuple[str, ...]
    sample: np.ndarray

    @classmethod
    def build(
        cls,
        innovation: np.ndarray,
        jacobian: np.ndarray,
        variance: np.ndarray,
        valid: np.ndarray,
        names: Sequence[str],
        sample: np.ndarray | None = None,
    ) -> MeasurementRows:
        """Rows with invalid entries zeroed in y and H; ``variance`` broadcast to (K, m)."""
        valid = np.asarray(valid, dtype=bool)
        m = valid.shape[1]
        return cls(
            innovation=np.where(valid, innovation, 0.0),
            jacobian=np.where(valid[..., None], jacobian, 0.0),
            variance=np.broadcast_to(np.asarray(variance, dtype=np.float64), valid.shape),
            valid=valid,
            names=tuple(names),
            sample=np.full(m, -1, dtype=np.intp) if sample is None else np.asarray(sample),
        )

    @classmethod
    def from_kernel(
        cls,
        rows: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
        names: tuple[str, ...],
    ) -> MeasurementRows:
        """Rows from a compiled model's (innovation, H, variance, valid), whose invalid rows
        are already zero (what :meth:`build` would make of them); not tied to samples."""
        innovation, jacobian, variance, valid = rows
        return cls(
            innovation=innovation,
            jacobian=jacobian,
            variance=variance,
            valid=valid,
            names=tuple(names),
            sample=np.full(len(names), -1, dtype=np.intp),
        )

    @classmethod
    def empty(cls, runs: int, state_dim: int) -> MeasurementRows:
        return cls.build(
            np.zeros((runs, 0)),
            np.zeros((runs, 0, state_dim)),
            np.zeros((runs, 0)),
            np.zeros((runs, 0), dtype=bool),
            (),
        )

    @property
    def size(self) -> int:
        return len(self.names)

    def named(self, name: str) -> np.ndarray:
        """(m,) bool: the rows called ``name``."""
        return np.array([n == name for n in self.names], dtype=bool)

    def keep(self, accepted: np.ndarray, rows: np.ndarray) -> MeasurementRows:
        """These rows with the entries of ``rows`` ((m,) bool, or the r row indices) that
        ``accepted`` (K, r) rejects zeroed and marked invalid."""
        keep = np.ones_like(self.valid)
        keep[:, rows] = accepted
        valid = self.valid & keep
        return replace(
            self,
            innovation=np.where(keep, self.innovation, 0.0),
            jacobian=np.where(keep[..., None], self.jacobian, 0.0),
            valid=valid,
        )

    def noise_variances(self) -> np.ndarray:
        """(K, m) the diagonal of R; rows without data get variance 1 (their H is zero)."""
        return np.where(self.valid, self.variance, 1.0)

    def noise_covariance(self) -> np.ndarray:
        """(K, m, m) diagonal R (:meth:`noise_variances`)."""
        return diagonal_covariance(self.noise_variances())

    @staticmethod
    def stack(groups: Sequence[MeasurementRows]) -> MeasurementRows:
        """One group of all rows, in order."""
        return MeasurementRows(
            innovation=np.concatenate([g.innovation for g in groups], axis=1),
            jacobian=np.concatenate([g.jacobian for g in groups], axis=1),
            variance=np.concatenate([g.variance for g in groups], axis=1),
            valid=np.concatenate([g.valid for g in groups], axis=1),
            names=tuple(n for g in groups for n in g.names),
            sample=np.concatenate([g.sample for g in groups]),
        )


class PoseQuery(Protocol):
    """What any filtering scheme can say about its pose at instants inside the current block.

    ``heading_at(times)`` → (heading (K, C) [rad] wrapped, ∂heading/∂x (K, C, n)) and
    ``position_at(times)`` → (position (K, C, 2) [m], ∂position/∂x (K, C, 2, n)) of the estimate
    the filter linearises about (before the update), with x the scheme's filter state; and
    ``parameter(name)`` → (value (K,), ∂/∂x (K, n)) of a sensor parameter. Measurement models of
    absolute quantities (compass, position fixes) are written against this, so one model serves
    every architecture.
    """

    def heading_at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def position_at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def parameter(self, name: str) -> tuple[np.ndarray, np.ndarray]: ...


class BlockContext(PoseQuery, Protocol):
    """A scheme's view of one filter interval: the block's navigation inputs (``block``, a
    :class:`~fusion_arch.nav.preintegration.NavInputs`), the prior state, and
    ``linear_prediction(H)`` → (K, m): the part H (x̂⁻ − x_lin) of h(x̂⁻) not in the
    linearisation point (H δ̂⁻ for an error state, zero for a total state)."""

    @property
    def block(self) -> Any: ...

    @property
    def covariance(self) -> np.ndarray: ...

    def linear_prediction(self, jacobian: np.ndarray) -> np.ndarray: ...


class MeasurementModel(abc.ABC):
    """Base class of measurement models: :meth:`measure` gives the rows of one update.

    Subclasses state, in their docstring, h, H (and where it is evaluated) and R, with the
    reference they follow. ``stream`` is the SensorLog stream the rows come from; a scheme uses
    a model only when its log has that stream.
    """

    #: the SensorLog stream whose readings the rows hold
    stream: str = ""
    #: names of the rows every update has (empty for one row per sample, e.g. the compass)
    row_names: tuple[str, ...] = ()

    @abc.abstractmethod
    def measure(self, context: BlockContext) -> MeasurementRows:
        """The rows of this model for the update that ends ``context``'s block."""


#: Stream name -> factory(tuning) of the measurement model of an absolute pose measurement
#: (written against :class:`PoseQuery`, so every filtering scheme can fuse it). A model module
#: registers itself on import; ``fusion_arch.models`` imports every module of the package.
POSE_MEASUREMENTS: dict[str, Callable[[Any], MeasurementModel]] = {}


def register_pose_measurement(stream: str, factory: Callable[[Any], MeasurementModel]) -> None:
    """Declare the pose-measurement model of ``stream`` (``factory(tuning)`` builds it)."""
    POSE_MEASUREMENTS[stream] = factory


#: [s] time constant of the low-passed yaw rate at which rows whose H needs a turn rate evaluate
#: it (the schemes' yaw-rate and encoder rows): from earlier filter intervals only, so it holds
#: none of the current readings' noise, and smoothed, so it holds little of the noise the last
#: update put into the state estimates either.
LINEARISATION_RATE_TIME_CONSTANT_S = 0.5


def low_pass(previous: np.ndarray, value: np.ndarray, duration_s: float) -> np.ndarray:
    """First-order low pass over an interval of ``duration_s``:
    e^(−Δ/τ)·previous + (1 − e^(−Δ/τ))·value, τ = :data:`LINEARISATION_RATE_TIME_CONSTANT_S`."""
    keep = low_pass_keep(duration_s)
    return keep * previous + (1.0 - keep) * value


def low_pass_keep(duration_s: float) -> float:
    """e^(−Δ/τ): the weight :func:`low_pass` keeps of the previous value over ``duration_s``."""
    return float(np.exp(-float(duration_s) / LINEARISATION_RATE_TIME_CONSTANT_S))
