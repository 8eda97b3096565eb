"""A complete sweep run again launches nothing: complete jobs are filtered before launch.

:class:`SkipComplete` wraps the launcher (the sweeper plugin ``hydra/sweeper=nlgpc_resume``,
the default): before the launch it composes each job's config as the launcher will, and a
job whose directory holds a valid ``.complete.json`` for that config
(:mod:`experiments.app.sweep`) is reported as reused and not launched (on a cluster, no
task submitted). The other jobs keep their job numbers, one launch per run of consecutive
numbers, one after the other (Hydra's launchers number a batch's jobs consecutively). A
job folder without a marker costs no composition under the default ``subdir``.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd
from hydra.core.hydra_config import HydraConfig
from hydra.core.utils import JobReturn, JobStatus
from omegaconf import DictConfig, OmegaConf, open_dict

from .callbacks import job_label
from .console import IAE_WHOLE
from .io import write_text
from .sweep import MARKER, METRICS, REUSED, config_hash, is_complete, read_marker

DEFAULT_SUBDIR = "${hydra.job.num}"


def runs(indices: Sequence[int]) -> list[list[int]]:
    """``[0, 1, 3, 4, 5, 8]`` → ``[[0, 1], [3, 4, 5], [8]]``: runs of consecutive integers."""
    out: list[list[int]] = []
    for i in indices:
        if out and out[-1][-1] == i - 1:
            out[-1].append(i)
        else:
            out.append([i])
    return out


class SkipComplete:
    """A Hydra launcher that launches, through ``launcher``, only the incomplete jobs."""

    def __init__(self, launcher: Any, config: DictConfig, config_loader: Any) -> None:
        self.launcher = launcher
        self.config = config
        self.config_loader = config_loader
        subdir = OmegaConf.to_container(config.hydra.sweep, resolve=False).get("subdir")
        self.default_subdir = subdir == DEFAULT_SUBDIR
        self.launched = 0  # jobs handed to the launcher, over the whole sweep
        self.reused = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self.launcher, name)

    def launch(
        self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int
    ) -> Sequence[JobReturn]:
        """Launch the incomplete jobs of the batch; return every job's result in order."""
        results: list[JobReturn | None] = [
            self.complete(ov, initial_job_idx + i) for i, ov in enumerate(job_overrides)
        ]
        todo = [i for i, r in enumerate(results) if r is None]
        n_reused = len(job_overrides) - len(todo)
        if n_reused:
            print(
                f"resume: {n_reused} of {len(job_overrides)} jobs complete, not launched; "
                f"launching {len(todo)}",
                flush=True,
            )
        for group in runs(todo):
            batch = [job_overrides[i] for i in group]
            for i, r in zip(
                group, self.launcher.launch(batch, initial_job_idx + group[0]), strict=True
            ):
                results[i] = r
        self.launched += len(todo)
        self.reused += n_reused
        return [r for r in results if r is not None]

    def validate(self, batch: Sequence[Sequence[str]], first: int) -> None:
        """Compose each job of the batch (numbered from ``first``), as Hydra's sweeper
        checks them before a launch; the jobs :meth:`complete` will check go into the store
        of :func:`job_config`, so that each is composed once."""
        for i, overrides in enumerate(batch):
            if self.may_be_complete(first + i):
                job_config(self.config, self.config_loader, overrides, first + i)
            else:
                self.config_loader.load_sweep_config(self.config, list(overrides))

    def may_be_complete(self, num: int) -> bool:
        """Whether job ``num``'s folder may hold its outputs: it holds a marker (a folder
        named otherwise than by the job number is known only once composed)."""
        sweep_dir = Path(str(self.config.hydra.sweep.dir))
        return not self.default_subdir or (sweep_dir / str(num) / MARKER).is_file()

    def complete(self, overrides: Sequence[str], num: int) -> JobReturn | None:
        """The job's result if its directory holds its complete outputs, else None."""
        if not self.may_be_complete(num):
            return None  # nothing to reuse: no need to compose
        job_dir, task_cfg, sweep_config = job_config(
            self.config, self.config_loader, overrides, num, last=True
        )
        if not is_complete(job_dir, config_hash(task_cfg)):
            return None
        write_text("", job_dir / REUSED)
        metrics = pd.read_csv(job_dir / METRICS)
        iae = float(metrics["iae"].median()) if "iae" in metrics.columns else float("nan")
        result = JobReturn(
            overrides=list(overrides),
            cfg=task_cfg,
            hydra_cfg=sweep_config,
            working_dir=str(job_dir),
            task_name=str(sweep_config.hydra.job.name),
            status=JobStatus.COMPLETED,
            _return_value=iae,
        )
        print(f"{job_label(result)}: reused (not launched), {IAE_WHOLE} {iae:.4g}", flush=True)
        return result


JobConfig = tuple[Path, DictConfig, DictConfig]
# the jobs composed for one sweep's config (the object itself, so never a stale one):
# Hydra's check before the launch (SkipComplete.validate), the refusal of another config's
# jobs (finished_elsewhere) and the launcher's filter (complete) look at the same finished
# jobs, and a composition is most of a resumed job's cost. The
# filter takes each job's entry out (its JobReturn keeps the configs of a reused job), so
# the store holds at most the finished jobs not yet filtered (~0.8 MB each)
_composed: tuple[DictConfig | None, dict[tuple[int, tuple[str, ...]], JobConfig]] = (None, {})


def job_config(
    config: DictConfig,
    config_loader: Any,
    overrides: Sequence[str],
    num: int,
    *,
    last: bool = False,
) -> JobConfig:
    """Job ``num``'s directory, task config and whole config, composed as the launcher will
    (once per job of the sweep whose config is ``config``; ``last``: this is the job's last
    check, its entry is taken out)."""
    global _composed
    if _composed[0] is not config:
        _composed = (config, {})
    jobs = _composed[1]
    key = (num, tuple(overrides))
    found = jobs.pop(key, None) if last else jobs.get(key)
    if found is None:
        found = _compose_job(config, config_loader, overrides, num)
        if not last:
            jobs[key] = found
    return found


def _compose_job(
    config: DictConfig, config_loader: Any, overrides: Sequence[str], num: int
) -> JobConfig:
    sweep_config = config_loader.load_sweep_config(config, list(overrides))
    with open_dict(sweep_config.hydra.job):
        sweep_config.hydra.job.num = num  # as the launchers set them
        sweep_config.hydra.job.id = f"job_id_for_{num}"
    hydra_config = HydraConfig.instance()
    previous = hydra_config.cfg
    hydra_config.set_config(sweep_config)  # ${hydra:...} resolves as in the job
    try:
        job_dir = Path(str(sweep_config.hydra.sweep.dir)) / str(sweep_config.hydra.sweep.subdir)
        task_cfg = copy.deepcopy(sweep_config)
        with open_dict(task_cfg):
            del task_cfg["hydra"]
        OmegaConf.resolve(task_cfg)  # while ${hydra:...} resolves as in the job
    finally:
        hydra_config.cfg = previous
    return job_dir, task_cfg, sweep_config


def finished_elsewhere(
    config: DictConfig, config_loader: Any, jobs: Sequence[Sequence[str]]
) -> list[tuple[int, Path]]:
    """``(num, job_dir)`` of the jobs whose folder holds a finished job of another config.

    Finished: a valid ``.complete.json`` (:func:`experiments.app.sweep.read_marker`). The
    sweep would otherwise run those jobs again and replace their results.
    """
    subdir = OmegaConf.to_container(config.hydra.sweep, resolve=False).get("subdir")
    sweep_dir = Path(str(config.hydra.sweep.dir))
    out = []
    for num, overrides in enumerate(jobs):
        if subdir == DEFAULT_SUBDIR and not (sweep_dir / str(num) / MARKER).is_file():
            continue
        job_dir, task_cfg, _ = job_config(config, config_loader, overrides, num)
        marker = read_marker(job_dir)
        if marker is not None and marker["config_sha256"] != config_hash(task_cfg):
            out.append((num, job_dir))
    return out


SWEEPER = "hydra_plugins.nlgpc_resume.resume_sweeper.ResumeSweeper"


def register_sweeper() -> None:
    """Make sure Hydra knows the sweeper plugin, also when nlgpc is installed editable.

    Hydra finds plugins by walking the ``hydra_plugins`` namespace package's folders;
    an editable install (``make venv``) maps ``hydra_plugins.nlgpc_resume`` through an
    import hook that such a walk cannot see, so the plugin is registered here by hand
    when the scan missed it (an installed wheel needs no help).
    """
    from hydra.core.plugins import Plugins

    plugins = Plugins.instance()
    if SWEEPER not in plugins.class_name_to_class:
        from hydra_plugins.nlgpc_resume.resume_sweeper import ResumeSweeper

        plugins._register(ResumeSweeper)
