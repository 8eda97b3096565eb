"""The sweep callback (``hydra.callbacks`` in ``configs/config.yaml``).

In each job of a multirun: records its number and overrides at the start (``.job.json``);
at the end writes its completion marker (:mod:`experiments.app.sweep`) and one line
naming its overrides. At the multirun's end: ``summary.csv`` at the sweep's root
(:mod:`experiments.app.collect`). A single run is left alone.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from hydra.core.utils import JobReturn, JobStatus
from hydra.experimental.callback import Callback
from hydra.types import RunMode
from omegaconf import DictConfig

from .collect import describe, write_summary
from .console import IAE_WHOLE
from .sweep import ERROR, mark_complete, was_reused, write_job


def job_label(job_return: JobReturn) -> str:
    """``job 3 [controller.lam=0.01 seed=1]``: the job's number and its overrides."""
    hydra_cfg = job_return.hydra_cfg
    num = hydra_cfg.hydra.job.get("num", "?") if hydra_cfg is not None else "?"
    return f"job {num} [{' '.join(job_return.overrides or ())}]"


class SweepCallback(Callback):
    """Job records, completion markers and console lines per job; ``summary.csv`` per sweep."""

    def on_job_start(self, config: DictConfig, **kwargs: Any) -> None:
        hydra = config.hydra
        if hydra.mode == RunMode.MULTIRUN:
            write_job(Path(hydra.runtime.output_dir), hydra.job.num, list(hydra.overrides.task))

    def on_job_end(self, config: DictConfig, job_return: JobReturn, **kwargs: Any) -> None:
        hydra_cfg = job_return.hydra_cfg
        if hydra_cfg is None or job_return.cfg is None or hydra_cfg.hydra.mode != RunMode.MULTIRUN:
            return
        job_dir = Path(hydra_cfg.hydra.runtime.output_dir)
        if job_return.status != JobStatus.COMPLETED:
            err = job_return._return_value
            print(f"{job_label(job_return)}: FAILED ({type(err).__name__}: {err})", flush=True)
            return
        done = mark_complete(job_dir, job_return.cfg)
        value = job_return.return_value
        iae = (
            f"{IAE_WHOLE} {value:.4g}" if isinstance(value, float) and math.isfinite(value) else ""
        )
        if was_reused(job_dir):
            how = "reused"
        elif done:
            how = "done"
        else:
            how = "failed" if (job_dir / ERROR).is_file() else "not complete"
        print(f"{job_label(job_return)}: {', '.join(filter(None, [how, iae]))}", flush=True)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        if not sweep_dir.is_dir():
            return
        path, df = write_summary(sweep_dir)
        if not df.empty:
            print(f"summary: {describe(df)} -> {path}", flush=True)
            if config.get("plot"):  # plot=true: the sweep's metric against its swept key too
                from .plot import draw_after_run

                draw_after_run(sweep_dir, say=lambda line: print(line, flush=True))
