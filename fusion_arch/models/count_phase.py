r"""Encoder count-phase states: the tick quantisation as correlated, not white, noise.

A quadrature counter of tick length ℓ reports n(t) = ⌊D(t)/ℓ + φ⌋ ticks for the raw rim
distance D(t) (``fusion_arch.sensors.encoders``). Its *count phase* e(t) = frac(D/ℓ + φ)·ℓ ∈ [0, ℓ)
is the part of the distance the counter has not shown yet: the measured raw distance over
(a, b] is D_b − D_a − (e_b − e_a). Consecutive readings share a phase (one interval's end is the
next one's start), so their errors are negatively correlated and telescope; treating them as white
— right only when a filter interval spans many samples — over-weights high-rate updates.

State (per wheel w ∈ {L, R}, centred ε = e − ℓ/2, variance ℓ²/12, metres of raw distance):
``phase_<w>_start`` ε_s (the phase at the filter interval's start) and ``phase_<w>_end`` ε_e (at
its end, the filter time). Prediction over an interval (Bar-Shalom, Li & Kirubarajan 2001 §11.6,
augmenting the state with correlated measurement noise):

    ε_s ← ε_e,    ε_e ← w ~ N(0, ℓ²/12) if the wheel counted a tick in the interval, else ε_e,

(a wheel that stands still keeps its phase; one that moves by a tick or more is taken to land on
an independent phase). Where the phases enter, with s_w the wheel's scale correction:

* raw interval-mean wheel speed (direct filter): r_meas = r_true − (ε_e − ε_s)/ΔT;
* encoder yaw rate over the interval (indirect yaw-rate row):
  ω_meas − ω_true = −[(1 + s_R)(ε_e,R − ε_s,R) − (1 + s_L)(ε_e,L − ε_s,L)]/(b ΔT);
* encoder speed of the last navigation step (indirect velocity row), from the phase e_{J−1} at
  the step's start to e_J = ε_e: v_meas − v_true = −½ Σ_w (1 + s_w)(ε_e,w − e_{J−1,w})/Δt_J, with
  e_{J−1} = ε_s when the interval is one step, else an intermediate phase (white, ℓ²/12);
* the navigation's distance over the interval (indirect schemes, δ = true − navigation):
  δd = ½ Σ_w (1 + s_w)(ε_e,w − ε_s,w), added to the position error along the final heading
  (the intermediate phases' effect through the heading change within one interval, ~ℓ·Δθ, is
  neglected).

With ℓ = 0 (no quantisation, or a tuning without it) every phase has zero variance and the model
reduces to white noise. Verified in ``tests/models/test_count_phase.py`` against the simulated
encoder's own counting.
"""

from __future__ import annotations

import numpy as np

from fusion_arch.jit import contiguous
from fusion_arch.models.base import StateLayout
from fusion_arch.nav.preintegration import NavInputs

#: Names of the four count-phase states, in state order.
PHASE_NAMES: tuple[str, ...] = (
    "phase_left_start",
    "phase_right_start",
    "phase_left_end",
    "phase_right_end",
)
N_PHASES = len(PHASE_NAMES)
START, END = slice(0, 2), slice(2, 4)


def phase_variance(tick_length_m: float) -> float:
    """[m²] variance ℓ²/12 of a count phase uniform over one tick."""
    return float(tick_length_m) ** 2 / 12.0


def wheels_counting(block: NavInputs) -> np.ndarray:
    """(K, 2) bool: the wheel's raw distance over the block is non-zero (a tick was counted;
    a standing quantised wheel reads exactly zero)."""
    left = np.sum(np.where(block.encoder_available, block.encoder_left * block.dt, 0.0), axis=1)
    right = np.sum(np.where(block.encoder_available, block.encoder_right * block.dt, 0.0), axis=1)
    return np.stack([left != 0.0, right != 0.0], axis=1)


def phase_transition(block: NavInputs, tick_length_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(F (K, 4, 4), G (K, 4, 2)): new phases = F · old phases + G · w, w ~ N(0, ℓ²/12 I₂)."""
    counting = wheels_counting(block).astype(np.float64)
    k = counting.shape[0]
    f = np.zeros((k, N_PHASES, N_PHASES))
    g = np.zeros((k, N_PHASES, 2))
    for w in range(2):
        f[:, START.start + w, END.start + w] = 1.0  # ε_s ← ε_e
        f[:, END.start + w, END.start + w] = 1.0 - counting[:, w]  # kept while standing
        g[:, END.start + w, w] = counting[:, w]
    return f, g


def encoder_rate_columns(
    scale_left: np.ndarray, scale_right: np.ndarray, track: np.ndarray, span: np.ndarray
) -> np.ndarray:
    """(K, 4) ∂(ω_enc,meas − ω_true)/∂(ε_s,L, ε_s,R, ε_e,L, ε_e,R) over a span ΔT [s]."""
    one_l, one_r = 1.0 + scale_left, 1.0 + scale_right
    per = 1.0 / (track * span)
    return np.stack([-one_l * per, one_r * per, one_l * per, -one_r * per], axis=1)


def with_count_phases(
    transition: np.ndarray,
    process_noise: np.ndarray,
    block: NavInputs,
    tick_length_m: float,
    compiled: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """A core transition F (K, n, n) and noise Q ((K,) n, n) with the count phases appended as
    the last four states (:func:`phase_transition`), no coupling between them. ``compiled``:
    one numba call (:func:`fusion_arch.nav.compiled.count_phase_transition` without position
    coupling); else the numpy route below, its reference (equal,
    ``tests/nav/test_compiled_context_rows.py``)."""
    if compiled:
        from fusion_arch.nav.compiled import count_phase_transition  # numba: on first use

        runs = transition.shape[0]
        if process_noise.ndim == 2:
            process_noise = np.repeat(process_noise[None], runs, axis=0)
        return count_phase_transition(
            contiguous(transition),
            contiguous(process_noise),
            contiguous(block.encoder_left),
            contiguous(block.encoder_right),
            contiguous(block.encoder_available, np.bool_),
            contiguous(block.dt),
            np.zeros((runs, 10)),
            np.zeros(runs),
            phase_variance(tick_length_m),
            False,
        )
    f_phase, g_phase = phase_transition(block, tick_length_m)
    k, n = transition.shape[0], transition.shape[-1]
    f = np.zeros((k, n + N_PHASES, n + N_PHASES))
    f[:, :n, :n] = transition
    f[:, n:, n:] = f_phase
    q = np.zeros_like(f)
    q[:, :n, :n] = process_noise
    q[:, n:, n:] = phase_variance(tick_length_m) * g_phase @ np.swapaxes(g_phase, 1, 2)
    return f, q


def initial_covariance(
    layout: StateLayout,
    leading_std: np.ndarray,
    parameter_std: np.ndarray,
    tick_length_m: float,
) -> np.ndarray:
    """P₀ of a layout that starts with ``leading_std`` states, then the ten parameters, then
    the count phases: diagonal, and the phases of a robot standing at the start (start and end
    phase the same, variance ℓ²/12)."""
    n = layout.size
    p0 = np.zeros((n, n))
    stds = np.concatenate([leading_std, parameter_std])
    p0[: stds.size, : stds.size] = np.diag(stds**2)
    phases = layout.group("count_phases")
    variance = phase_variance(tick_length_m)
    for w in range(2):
        i, j = phases[START.start + w], phases[END.start + w]
        p0[i, i] = p0[j, j] = p0[i, j] = p0[j, i] = variance
    return p0
