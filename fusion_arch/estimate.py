"""Estimate: what a scheme returns for the K runs of one SensorLog (docs/architecture.md §2).

Shapes (K runs, T navigation-grid samples, U filter updates, C compass samples):

* ``t`` (T,), ``pose`` (K, T, 3): x [m], y [m], θ [rad] wrapped to (-π, π] — the scheme's output
  pose (for the feed-forward scheme: navigation plus estimated error).
* ``update_t`` (U,): the filter's update times; ``pose_covariance`` (K, U, 3, 3) [m², m·rad, rad²]
  of the output pose just after each update; ``parameters`` (K, U, 10) the estimated sensor
  parameters (order :data:`fusion_arch.nav.parameters.PARAMETER_NAMES`, correction form);
  ``parameter_std`` (K, U, 10) their standard deviations.
* ``nis`` (K, U): normalised innovation squared of each update, NaN where nothing was updated;
  ``nis_dof`` (K, U) its degrees of freedom (the number of scalar measurements used).
* ``compass_t`` (C,), ``compass_accepted`` (K, C) bool: every acceptance decision;
  ``compass_field_ok`` (K, C) bool: the magnetometer tests alone (before any innovation gate).
* ``degraded`` (K, T) bool: a navigation step ran without one of the streams it normally uses.
* ``counts``: numbers of filter updates, navigation steps, compass samples used, and so on.
* ``timing``: wall seconds spent in ``navigation``, ``filter`` and ``total`` (a compiled loop,
  ``filter.compiled_loop``, does not split its one call: all of it is ``filter``).
* ``flags``: reason → (K,) bool, what the scheme itself saw go wrong in a run (e.g.
  "covariance not finite"); read by the divergence rule
  (``fusion_arch.metrics.divergence``).
* ``run_counts``: name → (K,) int, events counted per run, e.g. ``parameter_bound_hits`` (a
  parameter estimate clipped onto ``filter.parameter_bounds``; one per parameter and update).
* decimation: with ``filter.record_every`` = N > 1 a filtering scheme keeps only every N-th
  sample of ``t`` / ``pose`` / ``degraded`` and of the per-update arrays (``update_t`` …
  ``nis_dof``), and always the last one (:class:`fusion_arch.schemes.base.Decimation`), so a long
  log's Estimate grows N times slower; ``counts`` still count every update and step.
* ``description``: what the scheme declares about itself
  (:class:`~fusion_arch.schemes.base.SchemeDescription`: kind, state layout, streams, rows).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Estimate:
    scheme: str
    t: np.ndarray
    pose: np.ndarray
    update_t: np.ndarray
    pose_covariance: np.ndarray
    parameters: np.ndarray
    parameter_std: np.ndarray
    nis: np.ndarray
    nis_dof: np.ndarray
    compass_t: np.ndarray
    compass_accepted: np.ndarray
    compass_field_ok: np.ndarray
    degraded: np.ndarray
    counts: Mapping[str, int] = field(default_factory=dict)
    timing: Mapping[str, float] = field(default_factory=dict)
    flags: Mapping[str, np.ndarray] = field(default_factory=dict)
    run_counts: Mapping[str, np.ndarray] = field(default_factory=dict)
    description: Any = None

    @property
    def runs(self) -> int:
        return int(self.pose.shape[0])

    def validate(self) -> None:
        """Check the shapes against each other (used by the contract tests)."""
        k, n = self.pose.shape[0], self.t.shape[0]
        u, c = self.update_t.shape[0], self.compass_t.shape[0]
        expected = {
            "pose": (k, n, 3),
            "pose_covariance": (k, u, 3, 3),
            "parameters": (k, u, 10),
            "parameter_std": (k, u, 10),
            "nis": (k, u),
            "nis_dof": (k, u),
            "compass_accepted": (k, c),
            "compass_field_ok": (k, c),
            "degraded": (k, n),
        }
        for name, shape in expected.items():
            got = np.shape(getattr(self, name))
            if got != shape:
                raise ValueError(f"Estimate.{name}: expected shape {shape}, got {got}")
