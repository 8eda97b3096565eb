"""Run one closed-loop experiment composed from ``configs/``.

    python -m experiments.run plant=model2 controller=gpc controller.lam=0.1 seed=3
    python -m experiments.run -m controller.lam=1e-4,1e-2,1 seed=0,1,2

Writes ``trajectory.csv``, ``config.yaml`` and, last, ``metrics.csv`` (``plot=true``: also
``plot.png``, ``plot.pdf``) into a directory of its own, logs the console into ``run.log``
there and names it in its last line (README, "Where the output goes"). A bad value, a
schema chosen as an option, a run too large or a directory it cannot use is one line and
status 2 before any folder is made (:mod:`experiments.app.preflight`); legal settings that
cannot act are warned about first (:mod:`experiments.app.prerun`); a sweep's refused job
leaves ``error.txt`` and the sweep ends with status 2; Ctrl-C is one line and status 130;
``--help | head`` (a closed pipe) is one line and status 2.
"""

from __future__ import annotations

import logging
import os
import sys
from pathlib import Path

import hydra
import pandas as pd
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from .batch import write_run as run  # one run of cfg into out_dir
from .build import ConfigError
from .console import CLOSED, IAE_WHOLE, stdout_to_devnull
from .io import CONFIGS, write_text
from .locks import release
from .overrides import check_overrides
from .preflight import EXIT_REFUSED, REUSE, Refused, check_choices, check_dir_value, leave_nothing
from .resume import register_sweeper
from .schemas import register
from .sweep import ERROR, resume

register()
log = logging.getLogger("nlgpc")

EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports Ctrl-C


def console_line(row: dict) -> str:
    """The one line that sums up a run: what ran, its IAE and offset, its status."""
    status = row["status"]
    if row["unstable"]:
        status = f"{status} at t={row['unstable_at']:.0f} ({row['reason']})"
    elif row["reason"]:
        status = f"{status} ({row['reason']})"
    return (
        f"{row['name']}: {row['plant']} / {row['controller']} / seed {row['seed']}: "
        f"{IAE_WHOLE} {row['iae']:.4g}, max |offset| {row['max_abs_offset']:.3g} "
        f"(limit {row['offset_threshold']:.3g}), status {status}"
    )


def say_error(msg: str) -> None:
    """``msg`` on stderr, and into run.log like every console line (not for a refused run)."""
    print(msg, file=sys.stderr)
    record = log.makeRecord(log.name, logging.ERROR, __file__, 0, msg, None, None)
    for handler in logging.getLogger().handlers:
        if isinstance(handler, logging.FileHandler):
            handler.handle(record)


@hydra.main(version_base="1.3", config_path=str(CONFIGS), config_name="config")
def main(cfg: DictConfig) -> float:
    """Hydra entry point; returns the IAE so that sweepers can minimise it."""
    hc = HydraConfig.get()
    out_dir = Path(hc.runtime.output_dir)
    sweep = hc.mode == RunMode.MULTIRUN
    if (reused := resume(cfg)) is not None:
        return reused  # a sweep run again: this job's outputs are complete for this config
    if not sweep and Path(os.path.abspath(out_dir)) in REUSE:
        return reused_run(out_dir)  # Preflight found this very run there, finished
    try:
        check_choices(hc.runtime.choices)
        row = run(cfg, out_dir)
    except ConfigError as exc:
        msg = f"error: {exc}"
        if sweep:  # record it, let the other jobs run; the sweep's end reports it
            say_error(msg)
            write_text(msg + "\n", out_dir / ERROR)
            return float("nan")
        print(msg, file=sys.stderr)
        # an occupied directory's run.log is another run's: only the folders this process made
        leave_nothing(None if isinstance(exc, Refused) else out_dir)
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


DIR_KEYS = ("hydra.run.dir", "hydra.sweep.dir")
EMPTY = ("", "null", "''", '""')  # as typed on the command line


def check_dirs(args: list[str]) -> None:
    """Refuse ``hydra.run.dir=``, ``=null`` or ``~hydra.run.dir``, before Hydra composes.

    Empty, the run would write into the current folder; null, Hydra's own refusal is
    many lines. The value Hydra composed is checked again by the Preflight callback.
    """
    for arg in args:
        key, eq, value = arg.lstrip("+~").partition("=")
        if key in DIR_KEYS and (arg.startswith("~") or (eq and value.strip() in EMPTY)):
            check_dir_value(None, key)


def reused_run(out_dir: Path) -> float:
    """A single run whose directory holds this very run, finished: say so, return its IAE."""
    metrics = pd.read_csv(out_dir / "metrics.csv")
    iae = float(metrics["iae"].median()) if "iae" in metrics.columns else float("nan")
    log.info("finished earlier with this config, not run again (%s %.4g)", IAE_WHOLE, iae)
    log.info("output: %s", out_dir)
    return iae


def cli() -> None:
    """Console entry point: :func:`main` with Ctrl-C during composition handled too.

    A reader that closes the pipe early (``--help | head``) ends the command with one
    line and status 2 instead of a ``BrokenPipeError`` traceback.
    """
    CLOSED.clear()
    register_sweeper()
    try:
        check_dirs(sys.argv[1:])
        check_overrides(sys.argv[1:])  # Hydra's own messages for these are many lines, exit 1
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(EXIT_REFUSED)
    try:
        try:
            main()
        finally:
            sys.stdout.flush()  # a help text still buffered meets a closed pipe here
    except KeyboardInterrupt:
        leave_nothing()
        print("interrupted", file=sys.stderr)
        sys.exit(EXIT_INTERRUPTED)
    except BrokenPipeError:
        _closed_pipe()
    finally:
        release()  # the folder's OS lock (the kernel would release it at exit anyway)
    if CLOSED:  # the console's handler met the closed pipe (experiments.app.console)
        _closed_pipe()


def _closed_pipe() -> None:
    """stdout's reader is gone: say so once on stderr; stdout goes nowhere from now on."""
    stdout_to_devnull()  # the interpreter's last flush must not fail again
    print("error: stdout: the reader closed the pipe; the output was cut short", file=sys.stderr)
    sys.exit(EXIT_REFUSED)


if __name__ == "__main__":
    cli()
