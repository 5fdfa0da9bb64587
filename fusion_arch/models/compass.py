r"""Electronic-compass heading rows, one model for every filtering scheme.

Nasir & Roth (2012) eq. 38, correction form of this project: the corrected compass heading is
ψ = ψ_raw + b_c, so a raw reading is ψ_raw = θ(t_c) − b_c + v, v ~ N(0, σ_c² + σ_res²) (sensor
noise plus the disturbance the gate leaves in accepted readings,
:attr:`~fusion_arch.gating.CompassGate.residual_heading_variance`). For every compass sample of
the block, at its latency-corrected time t_c:

    y = wrap(ψ_raw + b̂_c − θ̂(t_c)) − H (x̂ − x_lin),      H = ∂θ(t_c)/∂x − ∂b_c/∂x,

with θ̂(t_c), ∂θ(t_c)/∂x and b̂_c, ∂b_c/∂x from the scheme's :class:`~fusion_arch.models.base.
PoseQuery` (the heading where the scheme linearises, before the update). H depends only on the
state and the block's timing, never on the compass reading, so E[H v] = 0. The rows are named
``"compass"``; the compass gate (:mod:`fusion_arch.filters.gating`) accepts or zeroes each.
"""

from __future__ import annotations

import numpy as np

from fusion_arch.angles import wrap_angle
from fusion_arch.models.base import BlockContext, MeasurementModel, MeasurementRows


class CompassHeading(MeasurementModel):
    """Heading rows of the block's compass samples; ``variance`` [rad²] per accepted reading."""

    stream = "compass"

    def __init__(self, variance: float) -> None:
        if not (np.isfinite(variance) and variance > 0):
            raise ValueError(f"compass variance must be a positive number of rad², got {variance}")
        self.variance = float(variance)

    def measure(self, context: BlockContext, compiled: bool = True) -> MeasurementRows:
        """The rows of the block's compass samples. A context with a ``compass_rows(variance)``
        (the error-state and the direct filter's contexts: one numba call each) gives them
        directly when ``compiled``; the generic route below, through the :class:`PoseQuery`
        (whose own queries may be compiled, each tested against its numpy route), is its
        reference."""
        block = context.block
        compass_rows = getattr(context, "compass_rows", None) if compiled else None
        if compass_rows is not None:
            count = np.shape(block.compass_time)[0]
            return MeasurementRows(
                *compass_rows(self.variance),
                names=("compass",) * count,
                sample=np.arange(count),
            )
        times = np.asarray(block.compass_time, dtype=np.float64)
        heading, d_heading = context.heading_at(times)
        bias, d_bias = context.parameter("b_compass")
        available = block.compass_available
        raw = np.where(available, block.compass_heading, 0.0)
        jacobian = d_heading - d_bias[:, None, :]
        residual = wrap_angle(raw + bias[:, None] - heading)
        return MeasurementRows.build(
            residual - context.linear_prediction(jacobian),
            jacobian,
            self.variance,
            available,
            ("compass",) * times.size,
            sample=np.arange(times.size),
        )
