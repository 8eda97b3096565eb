"""Run one closed-loop experiment composed from ``configs/``.

    python -m experiments.run plant=model2 controller=gpc controller.lam=0.1 seed=3
    python -m experiments.run experiment=fig8
    python -m experiments.run -m controller.lam=1e-4,1e-2,1 seed=0,1,2

Writes ``trajectory.csv``, ``metrics.csv`` and ``config.yaml`` (with ``plot=true``
also ``plot.png`` and ``plot.pdf``, :mod:`experiments.app.plot`) into a directory
of its own (``outputs/<name>/<time>_<id>/``; ``hydra.run.dir=DIR`` places it),
logs what the console shows into ``run.log`` there, and names the directory in
its last line.

Refusals and failures:

- a value out of range exits with status 2 and one line naming the key, before
  anything is simulated, and leaves no file behind; an unknown key or a wrong
  type is reported by Hydra itself (status 1);
- a directory that already holds a run's results is never written into;
- in a sweep (``-m``) a refused job is recorded (``error.txt`` in its
  directory), the other jobs run, and the sweep ends with one line per failed
  job and status 2;
- Ctrl-C stops with one line and status 130; files are written whole or not at all.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import hydra
import pandas as pd
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from .build import ConfigError, build, measure, trajectory_frame
from .io import CONFIGS, write_csv, write_text
from .resume import register_sweeper
from .schemas import register
from .sweep import resume

register()
log = logging.getLogger("nlgpc")

EXIT_REFUSED = 2  # a configuration error (ours); Hydra's own errors exit with 1
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports Ctrl-C
ERROR_FILE = "error.txt"  # a refused sweep job leaves its one-line reason here
RESULT_FILES = ("metrics.csv", "trajectory.csv")  # a directory holding these holds a run's results
HYDRA_MADE = ("run.log",)  # what Hydra itself may have created in a refused run's directory


class Refused(ConfigError):
    """The run was refused before simulating (bad config, or an occupied directory)."""


def run(cfg: DictConfig, out_dir: Path) -> dict:
    """Build, warn, simulate, measure ``cfg``; write its files into ``out_dir``; return the row.

    Everything is built (and so validated) before anything is simulated or written.
    With ``n_seeds > 1`` the seeds ``seed … seed+n_seeds−1`` run as one batch
    (:func:`experiments.app.batch.write_seeds`).
    """
    if cfg.n_seeds != 1:
        from .batch import write_seeds

        return write_seeds(cfg, out_dir)
    exp = build(cfg)
    for msg in exp.warnings:
        log.warning("warning: %s", msg)
    result = exp.run()
    row = measure(exp, result)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_csv(trajectory_frame(result, exp.scaling), out_dir / "trajectory.csv")
    write_text(OmegaConf.to_yaml(cfg, resolve=True), out_dir / "config.yaml")
    write_csv(pd.DataFrame([row]), out_dir / "metrics.csv")  # last: it marks the run complete
    return row


def console_line(row: dict) -> str:
    """The one line that sums up a run: what ran, its IAE and offset, its status."""
    status = row["status"]
    if row["unstable"]:
        status = f"{status} at t={row['unstable_at']:.0f} ({row['reason']})"
    elif row["reason"]:
        status = f"{status} ({row['reason']})"
    return (
        f"{row['name']}: {row['plant']} / {row['controller']} / seed {row['seed']}: "
        f"IAE {row['iae']:.4g}, max |offset| {row['max_abs_offset']:.3g} "
        f"(ok below {row['offset_threshold']:.3g}), status {status}"
    )


def say_error(msg: str) -> None:
    """``msg`` on stderr, and into run.log like every console line (not for a refused run)."""
    print(msg, file=sys.stderr)
    record = log.makeRecord(log.name, logging.ERROR, __file__, 0, msg, None, None)
    for handler in logging.getLogger().handlers:
        if isinstance(handler, logging.FileHandler):
            handler.handle(record)


def _check_free(out_dir: Path) -> None:
    """Refuse to write into a directory that already holds another run's results."""
    held = [f for f in RESULT_FILES if (out_dir / f).exists()]
    if held:
        raise Refused(
            f"hydra.run.dir: {out_dir} already holds a run's results ({', '.join(held)}); "
            "choose another directory or remove it"
        )


def _leave_nothing(out_dir: Path) -> None:
    """Remove what this refused run created: Hydra's log, then the directory if empty."""
    logging.shutdown()  # close run.log before removing it
    for name in HYDRA_MADE:
        (out_dir / name).unlink(missing_ok=True)
    cwd = Path.cwd().resolve()
    d = out_dir.resolve()
    while d != cwd and d.parent != d and d.is_dir() and not any(d.iterdir()):
        d.rmdir()  # the run's directory and the empty outputs/<name>/ above it
        d = d.parent


@hydra.main(version_base="1.3", config_path=str(CONFIGS), config_name="config")
def main(cfg: DictConfig) -> float:
    """Hydra entry point; returns the IAE so that sweepers can minimise it."""
    hc = HydraConfig.get()
    out_dir = Path(hc.runtime.output_dir)
    sweep = hc.mode == RunMode.MULTIRUN
    if (reused := resume(cfg)) is not None:
        return reused  # a sweep run again: this job's outputs are complete for this config
    try:
        if not sweep:
            _check_free(out_dir)
        row = run(cfg, out_dir)
    except ConfigError as exc:
        msg = f"error: {exc}"
        if sweep:  # record it, let the other jobs run; the sweep's end reports it
            say_error(msg)
            write_text(msg + "\n", out_dir / ERROR_FILE)
            return float("nan")
        print(msg, file=sys.stderr)
        if not isinstance(exc, Refused):
            _leave_nothing(out_dir)
        sys.exit(EXIT_REFUSED)
    except KeyboardInterrupt:
        say_error(f"interrupted: the run is incomplete (no metrics.csv in {out_dir})")
        sys.exit(EXIT_INTERRUPTED)
    if cfg.n_seeds == 1:  # a batch logged its own summary line
        log.info("%s", console_line(row))
    if cfg.plot:
        from .plot import draw_after_run

        draw_after_run(out_dir)
    log.info("output: %s", out_dir)
    return float(row["iae"])


def cli() -> None:
    """Console entry point: :func:`main` with Ctrl-C during composition handled too."""
    register_sweeper()
    try:
        main()
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        sys.exit(EXIT_INTERRUPTED)


if __name__ == "__main__":
    cli()
