"""``hydra/sweeper=nlgpc_resume``: Hydra's basic sweeper that launches only incomplete jobs.

The logic is the app's (:class:`experiments.app.resume.SkipComplete`), imported from
the package the task function lives in (``experiments`` in a checkout,
``nlgpc_experiments`` installed). Hydra imports every plugin module when any Hydra app
starts, so this one imports nothing of nlgpc until a sweep uses it.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig


class ResumeSweeper(BasicSweeper):
    """:class:`BasicSweeper` whose launcher skips the jobs whose outputs are complete."""

    def setup(
        self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig
    ) -> None:
        super().setup(hydra_context=hydra_context, task_function=task_function, config=config)
        package = sys.modules[task_function.__module__].__package__ or ""
        app = package.split(".")[0] or "experiments"
        resume = importlib.import_module(f"{app}.app.resume")
        assert self.launcher is not None
        self.launcher = resume.SkipComplete(self.launcher, config, hydra_context.config_loader)

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        """Hydra's check that every job of the batch composes, before the launch; a job
        whose folder holds a marker is composed into the filter's store, which then
        checks it without composing it again."""
        assert self.overrides is not None
        first = sum(len(b) for b in self.overrides[: self.batch_index - 1])
        self.launcher.validate(batch, first)
