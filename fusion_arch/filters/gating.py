"""Compass acceptance applied to measurement rows by name, for every filtering scheme.

The magnetometer criteria of a :class:`~fusion_arch.gating.CompassGate` (field strength,
inclination, minimum healthy time) are decided once per log, per compass sample
(:class:`CompassDecisions`). At each update the rows named ``"compass"`` of whatever measurement
model produced them are accepted only where the sample is available, its magnetometer tests
passed and — if the gate has one — the χ²(1) innovation gate ν'²/s' ≤ χ²₁(p) holds
(Bar-Shalom, Li & Kirubarajan 2001 §5.4), where ν' and s' are the row's innovation and its
variance given the interval's other rows (:func:`core_conditioned_compass`): what a sequential
update meets when it reaches the compass row after the wheel, gyro and accelerometer rows. Each
compass row is gated alone against that, not against the other compass rows. Against the prior
alone, the direct filter's gate was as wide as its heading is uncertain before the gyro row has
told it the interval's rate: at 10 Hz the last compass sample of an interval met a std of 1.8°
where the gyro leaves 0.76°, and the filter followed a parked van's 30° AHRS deflection by
creeping (held-out-like run 0: ATE 3.78 m against the truth, 1.58 m gated on the conditioned
innovation). Schemes whose navigation integrates the gyro are barely affected (their other rows
hardly inform the heading). Rejected rows are zeroed (no information) and every decision is
recorded, so its precision and recall can be scored against the truth disturbance flags.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace

import numpy as np

from fusion_arch.filters.consistency import chi2_gate_threshold
from fusion_arch.gating import CompassGate
from fusion_arch.jit import contiguous
from fusion_arch.log import SensorLog
from fusion_arch.models.base import MeasurementRows

#: The row name the compass gate acts on.
COMPASS_ROW = "compass"


@dataclass(frozen=True)
class CompassDecisions:
    """Per compass sample of the log: magnetometer-test result (K, C) and, filled in by the
    scheme as it goes, the final acceptance (K, C)."""

    time: np.ndarray
    field_ok: np.ndarray
    accepted: np.ndarray

    @classmethod
    def start(cls, gate: CompassGate, log: SensorLog) -> CompassDecisions:
        t, ok = gate.magnetometer_decisions(log)
        return cls(time=t, field_ok=ok, accepted=np.zeros_like(ok))


def innovation_gate(
    innovation: np.ndarray, variance: np.ndarray, probability: float | None
) -> np.ndarray:
    """True where a scalar innovation passes the χ²(1) gate ν²/S ≤ χ²₁(p) (all True if p is None)."""
    if probability is None:
        return np.ones(np.shape(innovation), dtype=bool)
    return innovation**2 <= chi2_gate_threshold(probability, 1) * variance


@functools.lru_cache(maxsize=64)
def _compass_columns(names: tuple[str, ...]) -> np.ndarray:
    """(c,) indices of the rows called :data:`COMPASS_ROW` (cached per row layout: not to be
    written to; writable, so the compiled gate is called with one array type)."""
    return np.flatnonzero(np.array([n == COMPASS_ROW for n in names], dtype=bool))


def gate_compass_rows(
    rows: MeasurementRows,
    covariance: np.ndarray,
    decisions: CompassDecisions,
    sample_index: np.ndarray,
    gate: CompassGate,
    compiled: bool = True,
) -> MeasurementRows:
    """``rows`` with the compass rows the gate rejects zeroed; decisions recorded.

    ``covariance`` (K, n, n) is the prior; ``sample_index`` maps the block's compass samples
    (``rows.sample``) to indices of the log's compass stream. ``compiled``: the acceptance and
    the zeroing in one numba call (:func:`fusion_arch.filters.compiled.gate_rows`); else the
    numpy route below, its reference (``tests/filters/test_compass_gate_rows.py``).
    """
    columns = _compass_columns(rows.names)
    if columns.size == 0:
        return rows
    index = sample_index[rows.sample[columns]]
    if compiled:
        return _gate_compiled(rows, covariance, decisions, index, gate, columns)
    innovation, variance = core_conditioned_compass(rows, covariance, columns)
    accept = rows.valid[:, columns] & decisions.field_ok[:, index]
    accept &= innovation_gate(innovation, variance, gate.chi2_probability)
    decisions.accepted[:, index] = accept
    return rows.keep(accept, columns)


def core_conditioned_compass(
    rows: MeasurementRows, covariance: np.ndarray, columns: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """((K, c) innovation, (K, c) its variance) of each compass row given the interval's other
    rows: the innovation a sequential update meets when it reaches that row after the core rows,
    ν' = ν − h K_c y_c, s' = h (P − K_c H_c P) hᵀ + r, K_c = P H_cᵀ (H_c P H_cᵀ + R_c)⁻¹."""
    core = np.setdiff1d(np.arange(rows.innovation.shape[1]), columns)
    h = rows.jacobian[:, columns]
    innovation, conditioned = rows.innovation[:, columns], covariance
    if core.size:
        innovation, conditioned = _given_core_rows(rows, covariance, core, columns, h)
    variance = np.einsum("kcn,knm,kcm->kc", h, conditioned, h) + rows.variance[:, columns]
    return innovation, variance


def _given_core_rows(
    rows: MeasurementRows,
    covariance: np.ndarray,
    core: np.ndarray,
    columns: np.ndarray,
    h: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """((K, c) innovation of the rows ``columns``, (K, n, n) covariance) after the ``core``
    rows' update (:func:`core_conditioned_compass`); ``h`` (K, c, n) those rows' Jacobian."""
    hc = rows.jacobian[:, core]
    # a row without data, or one that sees no state (H = 0: no information, and with r = 0 a
    # singular S_c), conditions nothing
    valid = rows.valid[:, core] & np.any(hc != 0.0, axis=2)
    hc = np.where(valid[..., None], hc, 0.0)
    yc = np.where(valid, rows.innovation[:, core], 0.0)
    rc = np.where(valid, rows.variance[:, core], 1.0)
    ph = np.einsum("knm,kcm->knc", covariance, hc)
    sc = np.einsum("kcn,knd->kcd", hc, ph) + rc[:, :, None] * np.eye(core.size)
    gain = np.linalg.solve(sc, np.swapaxes(ph, 1, 2))  # (K, m_c, n): S_c⁻¹ H_c P
    shift = np.einsum("kcn,kc->kn", gain, yc)  # P H_cᵀ S_c⁻¹ y_c, the core rows' δx
    conditioned = covariance - np.einsum("knc,kcm->knm", ph, gain)
    return rows.innovation[:, columns] - np.einsum("kcn,kn->kc", h, shift), conditioned


def _gate_compiled(
    rows: MeasurementRows,
    covariance: np.ndarray,
    decisions: CompassDecisions,
    index: np.ndarray,
    gate: CompassGate,
    columns: np.ndarray,
) -> MeasurementRows:
    from fusion_arch.filters.compiled import gate_rows  # numba: loaded on first use

    probability = gate.chi2_probability
    threshold = -1.0 if probability is None else chi2_gate_threshold(probability, 1)
    accept, innovation, jacobian, valid = gate_rows(
        contiguous(rows.innovation),
        contiguous(rows.jacobian),
        contiguous(rows.variance),
        contiguous(rows.valid, np.bool_),
        columns,
        contiguous(covariance),
        np.ascontiguousarray(decisions.field_ok[:, index]),
        threshold,
    )
    decisions.accepted[:, index] = accept
    return replace(rows, innovation=innovation, jacobian=jacobian, valid=valid)
