"""A hand-made Estimate: poses only, no filter updates (for export and scoring tests)."""

from __future__ import annotations

import numpy as np

from fusion_arch.estimate import Estimate


def pose_only_estimate(t: np.ndarray, pose: np.ndarray, scheme: str = "hand_made") -> Estimate:
    """An Estimate of ``pose`` (K, T, 3) on ``t`` (T,) with no update, compass or parameter."""
    k, n = pose.shape[:2]
    return Estimate(
        scheme=scheme,
        t=t,
        pose=pose,
        update_t=np.zeros(0),
        pose_covariance=np.zeros((k, 0, 3, 3)),
        parameters=np.zeros((k, 0, 10)),
        parameter_std=np.zeros((k, 0, 10)),
        nis=np.zeros((k, 0)),
        nis_dof=np.zeros((k, 0)),
        compass_t=np.zeros(0),
        compass_accepted=np.zeros((k, 0), dtype=bool),
        compass_field_ok=np.zeros((k, 0), dtype=bool),
        degraded=np.zeros((k, n), dtype=bool),
    )
