"""What a run checks before Hydra creates anything: its options, its config, its directory.

:class:`Preflight` is the first of ``hydra.callbacks`` (``configs/config.yaml``). For a
single run, ``on_run_start`` (before Hydra makes the run's directory) refuses a schema
chosen as an option (``plant=hammerstein_schema``), builds the experiment (so every
value, horizon and size is checked) and prepares the run's directory
(:func:`prepare_run_dir`: not a file, not another run's, writable), recording every
folder this process creates; a refusal is one line on stderr, status 2, and removes
exactly those folders. For a sweep, ``on_multirun_start`` refuses a sweep of no job
(``seed=range(0)``) and records the sweep's job list (``.sweep.json``, read by
:mod:`experiments.app.collect` to list jobs that never started).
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
from .errors import ConfigError
from .io import write_text
from .schemas import group_options, schema_names
from .sweep import SWEEP_JOBS

EXIT_REFUSED = 2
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
CLAIM = ".claimed"  # made exclusively in a run's directory while the run uses it
CLAIMED: list[Path] = []  # this process's claim files


class Refused(ConfigError):
    """The run was refused before simulating (bad config, or a directory it cannot use)."""


def refuse(msg: str) -> None:
    """``error: msg`` on stderr, remove what this process made, exit with status 2."""
    print(f"error: {msg}", file=sys.stderr)
    leave_nothing()
    sys.exit(EXIT_REFUSED)


# --- the run's directory ----------------------------------------------------------------------


def check_free(out_dir: Path) -> None:
    """Refuse a directory that holds any file a run writes (another run's, whole or not)."""
    claim = Path(os.path.abspath(out_dir)) / CLAIM
    if claim.exists() and claim not in CLAIMED:
        raise Refused(
            f"hydra.run.dir: {out_dir} is in use by another run ({CLAIM}); choose another directory"
        )
    held = [f for f in RUN_FILES if (Path(out_dir) / f).exists()]
    if held:
        raise Refused(
            f"hydra.run.dir: {out_dir} already holds a run's files ({', '.join(held)}); "
            "choose another directory or remove them"
        )


def _missing(path: Path) -> tuple[list[Path], Path]:
    """The folders of ``path`` that do not exist (innermost first) and the first that does."""
    missing = []
    p = path
    while not os.path.lexists(p):
        missing.append(p)
        p = p.parent
    return missing, p


def _make_dirs(missing: list[Path]) -> list[Path]:
    """Create ``missing`` (innermost first, as :func:`_missing` lists them), recording each."""
    created: list[Path] = []
    try:
        for d in reversed(missing):
            d.mkdir()
            created.append(d)
            MADE.append(d)
    except BaseException:  # an OSError, or Ctrl-C: leave nothing either
        _remove_dirs(created)
        raise
    return created


def prepare_run_dir(out_dir: Path, *, key: str = "hydra.run.dir", free: bool = True) -> list[Path]:
    """Create ``out_dir`` if needed and check a file can be written there.

    Returns the folders created (outermost first) and adds them to :data:`MADE`;
    on any failure removes them again and raises :class:`Refused` naming ``key``.
    ``free``: refuse a directory holding a run's files (:func:`check_free`).
    """
    out = Path(os.path.abspath(out_dir))
    missing, p = _missing(out)
    if not p.is_dir():
        what = "is an existing file" if p == out else f"lies under {p}, an existing file"
        raise Refused(f"{key}: {out} {what}; choose a directory")
    if p == out and free:
        check_free(out)
    created: list[Path] = []
    try:
        created = _make_dirs(missing)
        fd, probe = tempfile.mkstemp(dir=out, prefix=".write-test.")
        os.close(fd)
        os.unlink(probe)
        if free:  # two runs started at once into one directory: the first claims it
            try:
                os.close(os.open(out / CLAIM, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644))
            except FileExistsError:
                _remove_dirs(created)
                raise Refused(
                    f"{key}: {out} is in use by another run ({CLAIM}); choose another directory"
                ) from None
            CLAIMED.append(out / CLAIM)
    except OSError as exc:
        _remove_dirs(created)
        raise Refused(
            f"{key}: cannot create or write into {out} ({exc.strerror or exc}); "
            "choose a writable directory"
        ) from None
    except BaseException:
        _remove_dirs(created)
        raise
    return created


def _remove_dirs(dirs: Iterable[Path]) -> None:
    for d in sorted(set(dirs), key=lambda p: len(p.parts), reverse=True):
        with contextlib.suppress(OSError):
            d.rmdir()  # only if empty: a file written there since is never removed
        if d in MADE:
            MADE.remove(d)


def release_claim() -> None:
    """Remove this process's claim files (the run is done, or refused)."""
    for claim in CLAIMED:
        claim.unlink(missing_ok=True)
    CLAIMED.clear()


def leave_nothing(out_dir: Path | None = None) -> None:
    """Remove what this refused run made: its ``run.log``, then the folders it created.

    ``run.log`` is this process's (:func:`check_free` refuses a directory that
    holds one); a folder is removed only if this process created it and it is
    empty. Folders that were there before, the user's own, are never removed.
    """
    import logging

    if out_dir is not None:
        for handler in logging.getLogger().handlers:
            if isinstance(handler, logging.FileHandler):
                handler.close()  # run.log, before removing it
        (Path(out_dir) / "run.log").unlink(missing_ok=True)
    release_claim()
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
        try:
            check_choices(config.hydra.runtime.choices)
            task = OmegaConf.masked_copy(config, [k for k in config if k != "hydra"])
            build(task)
            prepare_run_dir(Path(str(config.hydra.run.dir)))
        except ConfigError as exc:
            refuse(str(exc))

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(str(config.hydra.sweep.dir))
        try:
            jobs = sweep_jobs(config)
            # a sweep run again into its directory resumes (experiments.app.sweep)
            prepare_run_dir(sweep_dir, key="hydra.sweep.dir", free=False)
        except ConfigError as exc:
            refuse(str(exc))
            return
        if jobs is None:
            return
        record = [{"num": i, "overrides": job} for i, job in enumerate(jobs)]
        write_text(json.dumps(record, indent=1) + "\n", sweep_dir / SWEEP_JOBS)
