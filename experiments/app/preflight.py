"""What a run checks before Hydra creates anything: its options, its config, its directory.

:class:`Preflight`, the first of ``hydra.callbacks``: for a single run, ``on_run_start``
refuses a schema chosen as an option, builds the experiment (every value checked) and
prepares the run's directory (:func:`prepare_run_dir`: writable, locked by this process
(:mod:`experiments.app.locks`), no finished run of another config and no interrupted run
unless ``NLGPC_OVERWRITE=1``). For a sweep, ``on_multirun_start`` refuses a sweep of no
job, locks its folder, refuses job folders holding finished jobs of another config and
records the job list (``.sweep.json``, read by :mod:`experiments.app.collect`). A refusal
is one line on stderr, status 2, and removes exactly the folders this process made.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from .build import build
from .entry import ConfigError
from .io import write_text
from .locks import OVERWRITE_ENV, held_elsewhere, hold, overwrite, release
from .resume import finished_elsewhere
from .schemas import group_options, schema_names
from .sweep import MARKER, SWEEP_JOBS, config_hash

EXIT_REFUSED = 2  # a configuration error (ours); Hydra's own errors exit with 1
# what a run writes into its directory: a directory holding any of these is another run's
RUN_FILES = (
    "metrics.csv",
    "trajectory.csv",
    "config.yaml",
    "run.log",
    "bands.csv",
    "trajectories.csv",
    "error.txt",
)
SCHEMA_GROUPS = ("plant", "controller", "estimator")
BASIC_SWEEPER = "hydra._internal.core_plugins.basic_sweeper.BasicSweeper"

MADE: list[Path] = []  # the folders this process created for its run, outermost first
SWEEP_FILES = (SWEEP_JOBS, "summary.csv")  # at a sweep's root
# a single run's directory that holds a finished run of this very config: not run again
REUSE: list[Path] = []


class Refused(ConfigError):
    """The run was refused before simulating (bad config, or a directory it cannot use)."""


def refuse(msg: str) -> None:
    """``error: msg`` on stderr, remove what this process made, exit with status 2."""
    print(f"error: {msg}", file=sys.stderr)
    leave_nothing()
    sys.exit(EXIT_REFUSED)


# --- the run's directory ----------------------------------------------------------------------


def _finished_config(out_dir: Path) -> str | None:
    """The config hash of the finished run in ``out_dir`` (its ``config.yaml``), else None."""
    try:
        return config_hash(OmegaConf.load(Path(out_dir) / "config.yaml"))
    except Exception:  # missing, unreadable or not YAML: the finished run's config is unknown
        return None


def check_free(out_dir: Path, cfg_hash: str | None = None, *, key: str = "hydra.run.dir") -> bool:
    """Whether ``out_dir`` may take this run; True when it holds this very run, finished.

    A finished run (``metrics.csv``) of the config hashed ``cfg_hash`` is reused; one of
    another or an unknown config, or an interrupted run (a run's files, no
    ``metrics.csv``), is refused unless ``NLGPC_OVERWRITE=1``; a sweep's root always is.
    """
    out = Path(out_dir)
    swept = [f for f in SWEEP_FILES if (out / f).exists()]
    if swept:
        raise Refused(
            f"{key}: {out_dir} already holds a sweep ({', '.join(swept)}); choose another directory"
        )
    held = [f for f in RUN_FILES if (out / f).exists()]
    if not held:
        return False
    if "metrics.csv" in held:
        if cfg_hash is not None and _finished_config(out) == cfg_hash:
            return True
        if overwrite():
            return False
        raise Refused(
            f"{key}: {out_dir} already holds a finished run of another config "
            f"({', '.join(held)}); set {OVERWRITE_ENV}=1 to replace it, "
            "or choose another directory"
        )
    if overwrite():
        return False
    raise Refused(
        f"{key}: {out_dir} already holds an interrupted run ({', '.join(held)}; no metrics.csv, "
        f"so it never finished); set {OVERWRITE_ENV}=1 to run it again there, "
        "or remove the folder"
    )


def _clear(out_dir: Path) -> None:
    """Remove an earlier run's files (the user set ``NLGPC_OVERWRITE=1``)."""
    for name in (*RUN_FILES, MARKER, "plot.png", "plot.pdf"):
        (Path(out_dir) / name).unlink(missing_ok=True)


def check_enclosing(out: Path, key: str) -> None:
    """Refuse a directory inside a folder that another process's sweep or run holds."""
    for parent in out.parents:
        who = held_elsewhere(parent)
        if who is not None:
            raise Refused(
                f"{key}: {out} lies inside {parent}, in use by {who}; "
                "wait for it to end, or choose another directory"
            )


def _missing(path: Path) -> tuple[list[Path], Path]:
    """The folders of ``path`` that do not exist (innermost first) and the first that does."""
    missing = []
    p = path
    while not os.path.lexists(p):
        missing.append(p)
        p = p.parent
    return missing, p


def check_dir_value(value: Any, key: str) -> None:
    """Refuse an empty or null directory (``hydra.run.dir=``): it would be the current folder."""
    if value is None or not str(value).strip():
        raise Refused(
            f"{key}: is empty; give a directory ({key}=outputs/mine), or leave it out for a new one"
        )


def prepare_run_dir(
    out_dir: Path, *, key: str = "hydra.run.dir", free: bool = True, cfg_hash: str | None = None
) -> list[Path]:
    """Create ``out_dir`` if needed, check a file can be written there and lock it.

    Returns the folders created (outermost first, also added to :data:`MADE`); on any
    failure removes them and raises :class:`Refused` naming ``key`` (a folder another
    process holds: naming the holder). ``free``: :func:`check_free` under the lock, a
    folder holding this very run (``cfg_hash``), finished, recorded in :data:`REUSE`.
    """
    out = Path(os.path.abspath(out_dir))
    missing, p = _missing(out)
    if not p.is_dir():
        what = "is an existing file" if p == out else f"lies under {p}, an existing file"
        raise Refused(f"{key}: {out} {what}; choose a directory")
    check_enclosing(out, key)
    created: list[Path] = []
    try:
        for d in reversed(missing):  # outermost first, each recorded as it is made
            d.mkdir()
            created.append(d)
            MADE.append(d)
        fd, probe = tempfile.mkstemp(dir=out, prefix=".write-test.")
        os.close(fd)
        os.unlink(probe)
        who = hold(out)
        if who is not None:
            raise Refused(
                f"{key}: {out} is in use by {who}; wait for it to end, or choose another directory"
            )
        if free and check_free(out, cfg_hash, key=key):
            REUSE.append(out)
        elif free and overwrite():
            _clear(out)
    except OSError as exc:
        release(remove_created=True)
        _remove_dirs(created)
        raise Refused(
            f"{key}: cannot create or write into {out} ({exc.strerror or exc}); "
            "choose a writable directory"
        ) from None
    except BaseException:  # Ctrl-C: leave nothing either
        release(remove_created=True)
        _remove_dirs(created)
        raise
    return created


def _remove_dirs(dirs: Iterable[Path]) -> None:
    for d in sorted(set(dirs), key=lambda p: len(p.parts), reverse=True):
        with contextlib.suppress(OSError):
            d.rmdir()  # only if empty: a file written there since is never removed
        if d in MADE:
            MADE.remove(d)


def leave_nothing(out_dir: Path | None = None) -> None:
    """Remove what this refused run made: its ``run.log``, its lock files, its folders.

    Only empty folders this process created go; the user's own are never removed.
    """
    import logging

    if out_dir is not None:
        for handler in logging.getLogger().handlers:
            if isinstance(handler, logging.FileHandler):
                handler.close()  # run.log, before removing it
        (Path(out_dir) / "run.log").unlink(missing_ok=True)
    release(remove_created=True)
    _remove_dirs(list(MADE))


# --- options: schemas are not options ---------------------------------------------------------


def check_choices(choices: Any) -> None:
    """Refuse a schema chosen as a group option (``controller=gpc_schema``)."""
    for group in SCHEMA_GROUPS:
        chosen = choices.get(group) if choices is not None else None
        if chosen in schema_names(group):
            options = ", ".join(group_options(group)) or "the YAML files of configs/" + group
            raise Refused(
                f"{group}: {chosen} is the schema behind the options, not an option; "
                f"choose one of {options}"
            )


# --- sweeps -------------------------------------------------------------------------------------


def sweep_jobs(config: DictConfig) -> list[list[str]] | None:
    """Every job's overrides, in job order, as Hydra's basic sweeper expands them (else None)."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    sweeper = config.hydra.get("sweeper")
    if sweeper is None or not _expands_as_basic(str(sweeper.get("_target_"))):
        return None
    params = [f"{k}={v}" for k, v in (sweeper.get("params") or {}).items()]
    args = [*params, *OmegaConf.to_container(config.hydra.overrides.task, resolve=False)]
    overrides = OverridesParser.create().parse_overrides([str(a) for a in args])
    for ov in overrides:
        if ov.is_sweep_override() and not list(ov.sweep_string_iterator()):
            raise Refused(
                f"{ov.key_or_group}: {ov.input_line} gives no value, so the sweep has no job; "
                "give it at least one value"
            )
    batches = BasicSweeper.split_arguments(overrides, None)
    return [list(job) for batch in batches for job in batch]


def _expands_as_basic(target: str) -> bool:
    """Whether the sweeper ``target`` is Hydra's basic sweeper or a subclass of it (its jobs)."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.utils import get_class

    if target == BASIC_SWEEPER:
        return True
    try:
        return issubclass(get_class(target), BasicSweeper)
    except Exception:  # not importable here: its job list is unknown
        return False


class Preflight(Callback):
    """Checks before Hydra creates anything (see the module's docstring)."""

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        REUSE.clear()
        try:
            check_dir_value(config.hydra.run.get("dir"), "hydra.run.dir")
            check_choices(config.hydra.runtime.choices)
            task = OmegaConf.masked_copy(config, [k for k in config if k != "hydra"])
            build(task)
            prepare_run_dir(Path(str(config.hydra.run.dir)), cfg_hash=config_hash(task))
        except ConfigError as exc:
            refuse(str(exc))

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        try:
            check_dir_value(config.hydra.sweep.get("dir"), "hydra.sweep.dir")
            sweep_dir = Path(str(config.hydra.sweep.dir))
            jobs = sweep_jobs(config)
            # a sweep run again into its directory resumes (experiments.app.resume); the lock
            # keeps a second sweep (or a single run) out while this one lives
            prepare_run_dir(sweep_dir, key="hydra.sweep.dir", free=False)
            if jobs is not None and not overwrite():
                _refuse_other_config(config, sweep_dir, jobs)
        except ConfigError as exc:
            refuse(str(exc))
            return
        if jobs is None:
            return
        record = [{"num": i, "overrides": job} for i, job in enumerate(jobs)]
        write_text(json.dumps(record, indent=1) + "\n", sweep_dir / SWEEP_JOBS)


def _refuse_other_config(config: DictConfig, sweep_dir: Path, jobs: list[list[str]]) -> None:
    """Refuse a sweep one of whose jobs' folders holds a finished job of another config."""
    from hydra.core.global_hydra import GlobalHydra

    loader = GlobalHydra.instance().config_loader()
    others = finished_elsewhere(config, loader, jobs)
    if others:
        num, job_dir = others[0]
        more = f" (and {len(others) - 1} more)" if len(others) > 1 else ""
        raise Refused(
            f"hydra.sweep.dir: job {num}'s folder {job_dir} already holds a finished job of "
            f"another config{more}; set {OVERWRITE_ENV}=1 to replace them, or choose another "
            "hydra.sweep.dir"
        )
