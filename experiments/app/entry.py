"""How every ``python -m experiments.<module>`` command ends: its status, or Ctrl-C as one line.

    if __name__ == "__main__":
        command(main)

``main()`` may return its exit status (anything else is 0). Ctrl-C is one line on stderr
and status 130, SIGTERM status 143, after the cleanup of every ``with`` block; every file
is written whole or not at all (:func:`experiments.app.io.atomic_write`); worker processes
ignore SIGINT (:func:`ignore_sigint`). A bad results file
(:class:`experiments.app.csvfile.BadFile`) or a bad option (:class:`ConfigError`, whose
message starts with the option as typed) is one line on stderr and status 2.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from typing import NoReturn

from .csvfile import BAD_FILE_STATUS, BadFile
from .io import FIGURES, RESULTS


class ConfigError(ValueError):
    """A user's configuration error; its message is one line that names the key."""


INTERRUPTED = "interrupted: every file written before Ctrl-C is complete; nothing half-written"
TERMINATED = "terminated (SIGTERM)"


class Terminated(BaseException):
    """SIGTERM in a command's process: unwinds like Ctrl-C, so temporary folders and pools
    are cleaned up on the way out (Python's default would end the process on the spot)."""


def _terminate(signum: int, frame: object) -> None:
    raise Terminated


def command(main: Callable[[], object]) -> NoReturn:
    """Run ``main`` as a command: exit with its status, with 130 and one line on Ctrl-C,
    with 143 and one line on SIGTERM (both after the cleanup of every ``with`` block)."""
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        status = main()
    except (BadFile, ConfigError) as e:  # a bad file or a bad option: one line, status 2
        print(f"error: {e}", file=sys.stderr)
        sys.exit(BAD_FILE_STATUS)
    except KeyboardInterrupt:
        print(INTERRUPTED, file=sys.stderr)
        sys.exit(130)
    except Terminated:
        print(TERMINATED, file=sys.stderr)
        sys.exit(128 + signal.SIGTERM)
    finally:
        signal.signal(signal.SIGTERM, previous)
    sys.exit(status if isinstance(status, int) else 0)


def ignore_sigint() -> None:
    """Initializer of worker processes: Ctrl-C is the parent's to report (it ends the pool);
    SIGTERM (:func:`worker_pool`) also ends a worker's own pool, leaving no orphans."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _end_with_children)


def _end_with_children(signum: int, frame: object) -> None:
    import multiprocessing
    import os

    for child in multiprocessing.active_children():
        child.terminate()
    os._exit(128 + signum)


@contextmanager
def worker_pool(jobs: int) -> Iterator[ProcessPoolExecutor]:
    """A process pool whose workers ignore SIGINT and that Ctrl-C ends at once.

    ``ProcessPoolExecutor`` alone waits for every running task on the way out (minutes of
    a study); here an exception leaving the block cancels the queued tasks and
    terminates the workers, then propagates (to :func:`command`).
    """
    pool = ProcessPoolExecutor(max_workers=jobs, initializer=ignore_sigint)
    try:
        yield pool
    except BaseException:
        procs = list((getattr(pool, "_processes", None) or {}).values())  # CPython's pool
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            proc.terminate()
        for proc in procs:
            proc.join(timeout=5)
        raise
    pool.shutdown(wait=True)


def parse_command(
    doc: str,
    argv: Sequence[str] | None,
    *,
    results: str | None = None,
    figures: bool = False,
    workers: int | None = None,
    cache: str | None = None,
    json: bool = False,
    options: Callable[[argparse.ArgumentParser], object] | None = None,
) -> argparse.Namespace:
    """A study's or check's command line: the options they share, its own, parsed and checked.

    The description is ``doc``'s first line; ``options`` adds the command's own options
    first. Then ``results`` (its help) adds ``--results DIR`` (default ``results/``),
    ``figures`` ``--figures DIR`` (``figures/``), ``workers`` (the default) ``--workers N``,
    ``cache`` (its help) ``--cache DIR`` and ``json`` ``--json``.

    Raises
    ------
    ConfigError
        ``--workers`` below 1, or ``--cache`` naming a file (one line, status 2 under
        :func:`command`).
    """
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    if options is not None:
        options(p)
    if results is not None:
        p.add_argument("--results", type=Path, default=RESULTS, help=results or None)
    if figures:
        p.add_argument("--figures", type=Path, default=FIGURES)
    if workers is not None:
        p.add_argument(
            "--workers", type=int, default=workers, help="processes (numbers do not depend)"
        )
    if cache is not None:
        p.add_argument("--cache", type=Path, default=None, metavar="DIR", help=cache)
    if json:
        p.add_argument("--json", action="store_true", help="end with one JSON line")
    a = p.parse_args(argv)
    if workers is not None and a.workers < 1:
        raise ConfigError(f"--workers: must be >= 1, got {a.workers}")
    if cache is not None and a.cache is not None and a.cache.exists() and not a.cache.is_dir():
        raise ConfigError(f"--cache: {a.cache} is a file; give a directory")
    return a
