"""Batched Kalman filter kernels: the interface every backend implements.

Every scheme (direct EKF, pre-filters, indirect error-state filters) builds its own models and calls
the same two kernels: a covariance *prediction* and a measurement *update*. The kernels are batched
over a leading Monte Carlo axis of K runs (docs/architecture.md §5): mean ``x`` (K, n), covariance ``P``
(K, n, n). Model matrices are either shared by all runs, (n, n) / (m, n) / (m, m), or given per
run with the leading K axis.

Maths (Kalman 1960; notation of Simon 2006, *Optimal State Estimation*, Wiley)::

    predict   x⁻ = F x            (or a nonlinearly propagated mean, EKF / error-state schemes)
              P⁻ = F P Fᵀ + Q
    update    y  = z − h          innovation; h = H x⁻ for a linear model, h(x⁻) for an EKF;
                                  components that are angles are wrapped to (-π, π]
              S  = H P⁻ Hᵀ + R    innovation covariance
              K  = P⁻ Hᵀ S⁻¹      gain
              x⁺ = x⁻ + K y
              P⁺ = (I − K H) P⁻ (I − K H)ᵀ + K R Kᵀ

The covariance update is the Joseph form (Bucy & Joseph 1968, *Filtering for Stochastic Processes
with Applications to Guidance*; Simon 2006 §5.1): a sum of two positive semi-definite terms, valid
for any gain and much less sensitive to round-off than P⁺ = (I − K H) P⁻. Both kernels return
P symmetrised as (P + Pᵀ)/2.

Sequential processing (Simon 2006 §7.1): when R is diagonal, the m components are independent given
the state and can be processed one scalar at a time (no matrix inverse), with the same result as the
joint update. For an EKF the model is linearised once at the prior x⁻: the k-th scalar innovation is
``y_k = [z − h]_k − H_k (x_current − x⁻)``, which makes the sequential result exactly equal to the
joint update of the linearised model (for a linear model it is ``z_k − H_k x_current``).

Consistency (Bar-Shalom, Li & Kirubarajan 2001, *Estimation with Applications to Tracking and
Navigation*, §5.4): the normalised innovation squared ``NIS = yᵀ S⁻¹ y`` is χ²(m) distributed for a
consistent filter. With ``gate_probability`` p the update of a run is rejected (its x, P left at the
prior) when its NIS exceeds ``chi2.ppf(p, m)``. The sequential update gates on the *joint* NIS,
computed from the prior before any component is processed, so its accept/reject decisions equal
those of the joint update.

Consider states (Schmidt 1966; Simon 2006 §7.5): components named in ``consider`` are not
estimated — their gain rows are set to zero, so their mean never changes — but their uncertainty
and its correlation with the estimated states are carried, which keeps the covariance honest
about errors the filter cannot or must not estimate. The Joseph form is valid for this
sub-optimal gain. Consider states need the joint update: processing the components one at a time
with the gain rows zeroed at each step is a different (and worse) filter, since every step then
starts from a sub-optimal covariance.

Runs flagged inactive (``active=False``: a dropout in that run) are left untouched; their
innovation, innovation covariance and NIS are NaN and they are not ``accepted``. Their measurement
rows may hold anything (NaN included): backends never compute with them.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np

from fusion_arch.filters.consistency import chi2_gate_threshold

__all__ = ["KalmanBackend", "MeasurementProblem", "UpdateResult"]


@dataclass(frozen=True)
class UpdateResult:
    """Outcome of a batched measurement update (K runs, state dimension n, measurement dimension m).

    ``mean`` (K, n) and ``covariance`` (K, n, n) are the posterior (the prior for runs that were
    inactive or gated out); ``innovation`` (K, m), ``innovation_covariance`` (K, m, m) and ``nis``
    (K,) are computed from the prior and are NaN for inactive runs; ``accepted`` (K,) is True where
    the measurement was applied.
    """

    mean: np.ndarray
    covariance: np.ndarray
    innovation: np.ndarray
    innovation_covariance: np.ndarray
    nis: np.ndarray
    accepted: np.ndarray

    @property
    def x(self) -> np.ndarray:
        """Alias of :attr:`mean`."""
        return self.mean

    @property
    def P(self) -> np.ndarray:
        """Alias of :attr:`covariance`."""
        return self.covariance


@dataclass(frozen=True)
class MeasurementProblem:
    """Validated inputs of one update call (what a backend's private kernel receives).

    Model matrices keep the shape they were given in: shared (m, n) / (m, m) or per run (K, m, n) /
    (K, m, m). ``predicted_measurement`` is None for the linear model h = H x. ``gate_threshold`` is
    ``chi2.ppf(gate_probability, m)`` or None (no gate).
    """

    mean: np.ndarray
    covariance: np.ndarray
    measurement: np.ndarray
    measurement_matrix: np.ndarray
    measurement_noise_covariance: np.ndarray
    predicted_measurement: np.ndarray | None
    active: np.ndarray
    angle_components: tuple[int, ...]
    gate_threshold: float | None
    consider: tuple[int, ...] = ()

    @property
    def runs(self) -> int:
        return self.mean.shape[0]

    @property
    def state_dim(self) -> int:
        return self.mean.shape[1]

    @property
    def measurement_dim(self) -> int:
        return self.measurement.shape[1]


class KalmanBackend(abc.ABC):
    """Batched Kalman predict / update kernels (maths and references in the module docstring).

    Public methods validate shapes and options once, here, and hand plain float64 arrays to the
    backend's private kernels ``_predict``, ``_update`` and ``_update_sequential``.
    """

    @property
    @abc.abstractmethod
    def name(self) -> str:
        """Backend name as used by ``filter.backend`` in the config."""

    def prepare(self) -> None:
        """Load what the first kernel call would otherwise load inside a timed region (compiled
        code); default: nothing."""
        return None

    def predict(
        self,
        mean: np.ndarray,
        covariance: np.ndarray,
        transition_matrix: np.ndarray,
        process_noise_covariance: np.ndarray,
        propagated_mean: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Time update: ``x = F x`` (or ``propagated_mean``), ``P = F P Fᵀ + Q`` symmetrised.

        ``mean`` (K, n), ``covariance`` (K, n, n); ``transition_matrix`` and
        ``process_noise_covariance`` (n, n) or (K, n, n); ``propagated_mean`` (K, n) replaces F x
        when the scheme propagates the mean itself (EKF, error-state filters). Returns (x, P).
        """
        x, P = _check_state(mean, covariance)
        runs, n = x.shape
        F = _check_matrix("transition_matrix", transition_matrix, runs, (n, n))
        Q = _check_matrix("process_noise_covariance", process_noise_covariance, runs, (n, n))
        if propagated_mean is not None:
            propagated_mean = _check_array("propagated_mean", propagated_mean, (runs, n))
        return self._predict(x, P, F, Q, propagated_mean)

    def update(
        self,
        mean: np.ndarray,
        covariance: np.ndarray,
        measurement: np.ndarray,
        measurement_matrix: np.ndarray,
        measurement_noise_covariance: np.ndarray,
        *,
        predicted_measurement: np.ndarray | None = None,
        active: np.ndarray | None = None,
        angle_components: tuple[int, ...] = (),
        gate_probability: float | None = None,
        consider: tuple[int, ...] = (),
    ) -> UpdateResult:
        """Joint measurement update with the Joseph-form covariance update.

        ``measurement`` z (K, m); ``measurement_matrix`` H (m, n) or (K, m, n);
        ``measurement_noise_covariance`` R (m, m) or (K, m, m); ``predicted_measurement`` h (K, m)
        for an EKF (innovation z − h; default H x); ``active`` (K,) bool, runs not active are left
        untouched; ``angle_components`` innovation components wrapped to (-π, π];
        ``gate_probability`` p rejects runs whose NIS exceeds ``chi2.ppf(p, m)``; ``consider``
        state components are Schmidt consider states (module docstring).
        """
        problem = _measurement_problem(
            mean,
            covariance,
            measurement,
            measurement_matrix,
            measurement_noise_covariance,
            predicted_measurement,
            active,
            angle_components,
            gate_probability,
            consider,
        )
        return self._update(problem)

    def update_sequential(
        self,
        mean: np.ndarray,
        covariance: np.ndarray,
        measurement: np.ndarray,
        measurement_matrix: np.ndarray,
        measurement_noise_covariance: np.ndarray,
        *,
        predicted_measurement: np.ndarray | None = None,
        active: np.ndarray | None = None,
        angle_components: tuple[int, ...] = (),
        gate_probability: float | None = None,
    ) -> UpdateResult:
        """Same as :meth:`update`, processing the m scalar components one at a time.

        R must be diagonal. An EKF model is linearised once at the prior (module docstring). The
        reported innovation, innovation covariance and NIS are the joint ones computed from the
        prior, and the χ² gate uses that joint NIS, so decisions equal those of :meth:`update`.
        """
        problem = _measurement_problem(
            mean,
            covariance,
            measurement,
            measurement_matrix,
            measurement_noise_covariance,
            predicted_measurement,
            active,
            angle_components,
            gate_probability,
        )
        _check_diagonal(problem.measurement_noise_covariance, problem.active)
        return self._update_sequential(problem)

    def update_rows(
        self,
        mean: np.ndarray,
        covariance: np.ndarray,
        innovation: np.ndarray,
        measurement_matrix: np.ndarray,
        variances: np.ndarray,
    ) -> UpdateResult:
        """Sequential update of m independent scalar rows whose innovations are given.

        ``innovation`` y = z − h(x⁻) (K, m), ``measurement_matrix`` H (m, n) or (K, m, n),
        ``variances`` (K, m) the diagonal of R: the rows a filtering scheme's measurement models
        produce. Every run is active, no component is an angle (the models wrap their own
        residuals) and there is no gate. The result is :meth:`update_sequential`'s with R =
        diag(``variances``) and h = z − y, which is how this default computes it; a backend may
        do it without forming R.
        """
        y = np.asarray(innovation, dtype=np.float64)
        R = diagonal_covariance(_check_array("variances", variances, y.shape))
        return self.update_sequential(
            mean, covariance, y, measurement_matrix, R, predicted_measurement=np.zeros_like(y)
        )

    @abc.abstractmethod
    def _predict(
        self,
        x: np.ndarray,
        P: np.ndarray,
        F: np.ndarray,
        Q: np.ndarray,
        propagated_mean: np.ndarray | None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Kernel of :meth:`predict` on validated arrays."""

    @abc.abstractmethod
    def _update(self, problem: MeasurementProblem) -> UpdateResult:
        """Kernel of :meth:`update` on validated arrays."""

    @abc.abstractmethod
    def _update_sequential(self, problem: MeasurementProblem) -> UpdateResult:
        """Kernel of :meth:`update_sequential` on validated arrays (R known to be diagonal)."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


def symmetrise(matrices: np.ndarray) -> np.ndarray:
    """(A + Aᵀ)/2 over the last two axes."""
    return 0.5 * (matrices + np.swapaxes(matrices, -1, -2))


def per_run(matrix: np.ndarray, run: int) -> np.ndarray:
    """The matrix of one run from a shared (a, b) or per-run (K, a, b) model matrix."""
    return matrix if matrix.ndim == 2 else matrix[run]


def inactive_result(problem: MeasurementProblem) -> tuple[np.ndarray, ...]:
    """Outputs meaning 'nothing happened': prior x, P; NaN diagnostics; not accepted."""
    runs, m = problem.runs, problem.measurement_dim
    return (
        problem.mean.copy(),
        problem.covariance.copy(),
        np.full((runs, m), np.nan),
        np.full((runs, m, m), np.nan),
        np.full(runs, np.nan),
        np.zeros(runs, dtype=bool),
    )


def diagonal_covariance(variances: np.ndarray) -> np.ndarray:
    """(K, m, m) diagonal covariances of the (K, m) ``variances``."""
    runs, m = variances.shape
    R = np.zeros((runs, m, m))
    index = np.arange(m)
    R[:, index, index] = variances
    return R


def check_rows(label: str, value: np.ndarray, runs: int) -> np.ndarray:
    """``value`` as float64 (K, m) with m ≥ 1 (a measurement or innovation of K runs)."""
    rows = np.asarray(value, dtype=np.float64)
    if rows.ndim != 2 or rows.shape[0] != runs or rows.shape[1] < 1:
        raise ValueError(f"{label} must have shape ({runs}, m) with m >= 1, got {rows.shape}")
    return rows


def _check_array(label: str, value: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    array = np.asarray(value, dtype=np.float64)
    if array.shape != shape:
        raise ValueError(f"{label} must have shape {shape}, got {array.shape}")
    return array


def _check_state(mean: np.ndarray, covariance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(mean, dtype=np.float64)
    if x.ndim != 2 or x.shape[0] < 1 or x.shape[1] < 1:
        raise ValueError(f"mean must have shape (K, n) with K, n >= 1, got {x.shape}")
    P = _check_array("covariance", covariance, (x.shape[0], x.shape[1], x.shape[1]))
    return x, P


def _check_matrix(label: str, value: np.ndarray, runs: int, shape: tuple[int, int]) -> np.ndarray:
    array = np.asarray(value, dtype=np.float64)
    if array.shape not in (shape, (runs, *shape)):
        raise ValueError(f"{label} must have shape {shape} or {(runs, *shape)}, got {array.shape}")
    return array


def _check_active(active: np.ndarray | None, runs: int) -> np.ndarray:
    if active is None:
        return np.ones(runs, dtype=bool)
    mask = np.asarray(active)
    if mask.dtype != np.bool_ or mask.shape != (runs,):
        raise ValueError(
            f"active must be a boolean array of shape ({runs},), got {mask.dtype} {mask.shape}"
        )
    return mask


def _check_components(label: str, components: tuple[int, ...], size: int) -> tuple[int, ...]:
    indices = tuple(int(c) for c in components)
    if len(set(indices)) != len(indices) or any(not 0 <= c < size for c in indices):
        raise ValueError(
            f"{label} must be distinct indices in [0, {size}), got {tuple(components)}"
        )
    return indices


def _check_angle_components(components: tuple[int, ...], m: int) -> tuple[int, ...]:
    return _check_components("angle_components", components, m)


def _gate_threshold(gate_probability: float | None, m: int) -> float | None:
    if gate_probability is None:
        return None
    return chi2_gate_threshold(float(gate_probability), m)


def _check_diagonal(measurement_noise_covariance: np.ndarray, active: np.ndarray) -> None:
    R = measurement_noise_covariance
    if R.ndim == 3:
        R = R[active]  # inactive runs may hold anything
    if np.any(R[..., ~np.eye(R.shape[-1], dtype=bool)] != 0.0):
        raise ValueError(
            "update_sequential needs a diagonal measurement_noise_covariance (independent "
            "components); use update() for correlated measurement noise"
        )


def _measurement_problem(
    mean: np.ndarray,
    covariance: np.ndarray,
    measurement: np.ndarray,
    measurement_matrix: np.ndarray,
    measurement_noise_covariance: np.ndarray,
    predicted_measurement: np.ndarray | None,
    active: np.ndarray | None,
    angle_components: tuple[int, ...],
    gate_probability: float | None,
    consider: tuple[int, ...] = (),
) -> MeasurementProblem:
    x, P = _check_state(mean, covariance)
    runs, n = x.shape
    z = check_rows("measurement", measurement, runs)
    m = z.shape[1]
    H = _check_matrix("measurement_matrix", measurement_matrix, runs, (m, n))
    R = _check_matrix("measurement_noise_covariance", measurement_noise_covariance, runs, (m, m))
    h = None
    if predicted_measurement is not None:
        h = _check_array("predicted_measurement", predicted_measurement, (runs, m))
    return MeasurementProblem(
        mean=x,
        covariance=P,
        measurement=z,
        measurement_matrix=H,
        measurement_noise_covariance=R,
        predicted_measurement=h,
        active=_check_active(active, runs),
        angle_components=_check_angle_components(angle_components, m),
        gate_threshold=_gate_threshold(gate_probability, m),
        consider=_check_components("consider", consider, n),
    )
