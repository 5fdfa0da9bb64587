"""Hydra's basic sweeper, validating each swept value once instead of every job.

Hydra 1.3's ``BasicSweeper`` composes the config of *every* job of a batch in the parent before it
launches any (``Sweeper.validate_batch_is_legal``), 0.2–0.3 s each on the machines this project
is measured on: 11 s of the 56-job paper study, spent while no worker runs, and 5 min before the
first job of a 1,000-job sweep starts. :class:`FusionArchSweeper` is that sweeper with one change:
it composes a covering subset of the batch — the first job that holds an override not yet seen,
until every ``key=value`` of the batch has been composed once. A grid of 8 schemes × 7 rates
composes 14 jobs instead of 56; an unknown option or a bad value still fails before any job starts.
What is no longer checked before launching is a *combination* of values that composes alone but
not together; such a job fails in its worker (the launcher reports it; completed jobs keep their
results).

Hydra 1.3 finds plugins by scanning the ``hydra_plugins`` namespace package, which an editable
install does not expose to the scan (it installs a path hook the scan cannot list), so
``fusion_arch.experiment.main`` also registers the class explicitly (:func:`register`,
``Plugins.register``). The config is ``conf/hydra/sweeper/fusion_arch.yaml``, the default of
``conf/config.yaml``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from hydra.core.plugins import Plugins
from hydra.plugins.sweeper import Sweeper
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig

__all__ = ["FusionArchSweeper", "covering_jobs", "register"]


def covering_jobs(batch: Sequence[Sequence[str]]) -> list[Sequence[str]]:
    """The jobs of ``batch`` (override lists) to compose so that every override is composed once:
    each job that holds an override no earlier chosen job holds, in batch order."""
    seen: set[str] = set()
    chosen = []
    for overrides in batch:
        if not seen.issuperset(overrides):
            chosen.append(overrides)
            seen.update(overrides)
    return chosen


def _covering_basic_sweeper(max_batch_size: int | None, params: dict[str, str] | None) -> Any:
    """A ``BasicSweeper`` whose pre-launch validation composes :func:`covering_jobs`.

    The class is made when the sweeper is, not at import: Hydra's plugin scan re-executes the
    modules of ``hydra._internal.core_plugins``, which rebinds ``BasicSweeper`` (whose
    ``__init__`` names its own module global), so only a subclass of the class bound after the
    scan can be constructed."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

    class CoveringBasicSweeper(BasicSweeper):
        def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
            super().validate_batch_is_legal(covering_jobs(batch))

    return CoveringBasicSweeper(max_batch_size, params)


class FusionArchSweeper(Sweeper):
    """Hydra's basic sweeper with :func:`covering_jobs` validation (module doc): the same sweep,
    the same jobs in the same order."""

    def __init__(
        self, max_batch_size: int | None = None, params: dict[str, str] | None = None
    ) -> None:
        self.basic = _covering_basic_sweeper(max_batch_size, params)

    def setup(
        self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig
    ) -> None:
        self.basic.setup(hydra_context=hydra_context, task_function=task_function, config=config)

    def sweep(self, arguments: list[str]) -> Any:
        return self.basic.sweep(arguments)


def register() -> None:
    """Make the sweeper known to Hydra's plugin registry (idempotent)."""
    Plugins.instance().register(FusionArchSweeper)
