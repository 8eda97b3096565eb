"""A sweep's failed jobs, reported once at its end (a Hydra callback).

A job refused by validation inside a sweep writes its one-line reason to
``error.txt`` in its directory and returns, so that the other jobs still run
(see :mod:`experiments.run`). At the end of the sweep this callback prints one
line per failed job, with its overrides, and exits with status 2.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from .sweep import ERROR

EXIT_FAILED = 2


def failed_jobs(sweep_dir: Path) -> list[tuple[str, str]]:
    """``(job directory name, one-line reason)`` of each failed job under ``sweep_dir``."""
    out = []
    for err in sorted(Path(sweep_dir).glob(f"*/{ERROR}"), key=lambda p: _job_key(p.parent)):
        out.append((err.parent.name, err.read_text(encoding="utf-8").strip()))
    return out


def _job_key(job_dir: Path) -> tuple[int, str]:
    name = job_dir.name
    return (int(name), "") if name.isdigit() else (sys.maxsize, name)


class ReportFailures(Callback):
    """``on_multirun_end``: one line per failed job on stderr, then exit status 2."""

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        failed = failed_jobs(Path(config.hydra.sweep.dir))
        if not failed:
            return
        print(f"{len(failed)} job(s) of the sweep failed:", file=sys.stderr)
        for job, reason in failed:
            print(f"  job {job}: {reason}", file=sys.stderr)
        sys.exit(EXIT_FAILED)
