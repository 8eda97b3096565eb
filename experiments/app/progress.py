"""Progress of long local work: a tqdm bar on a terminal, plain log lines otherwise.

    for rec in progress(pool.map(run, tasks), total=len(tasks), desc="claims"):
        ...

On a terminal (a TTY, ``CI`` unset) a tqdm bar that clears itself; elsewhere a line at
every tenth of the work and one at the end (``claims: 394/788 (50%), 6.1 s``).
``NLGPC_PROGRESS=bar|log|off`` forces one. A step that is one call is :func:`stage`: a
line when it starts and one with its time when it ends. All on stderr.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from typing import TextIO, TypeVar

T = TypeVar("T")
MODES = ("bar", "log", "off")


def mode(stream: TextIO) -> str:
    """``bar`` on an interactive terminal, else ``log``; ``NLGPC_PROGRESS`` overrides."""
    forced = os.environ.get("NLGPC_PROGRESS", "").strip().lower()
    if forced in MODES:
        return forced
    interactive = hasattr(stream, "isatty") and stream.isatty()
    return "bar" if interactive and not os.environ.get("CI") else "log"


def progress(
    items: Iterable[T],
    *,
    total: int | None = None,
    desc: str = "",
    stream: TextIO | None = None,
    steps: int = 10,
) -> Iterator[T]:
    """Yield ``items`` unchanged while showing how far they have come.

    Parameters
    ----------
    items : iterable
        The work, consumed lazily (an iterator over results as they arrive works).
    total : int, optional
        The number of items; taken from ``len(items)`` when it has one.
    desc : str
        What is counted, the start of every line.
    stream : text stream, optional
        Where progress goes (default ``sys.stderr``).
    steps : int
        In log mode, the number of lines before the last one (one every 1/steps).
    """
    stream = sys.stderr if stream is None else stream
    if total is None and hasattr(items, "__len__"):
        total = len(items)  # type: ignore[arg-type]
    how = mode(stream)
    if how == "off":
        yield from items
        return
    if how == "bar":
        from tqdm import tqdm

        yield from tqdm(items, total=total, desc=desc, file=stream, leave=False)
        return
    t0 = time.perf_counter()
    done = 0
    next_line = 1
    for item in items:
        yield item
        done += 1
        if total and done * steps >= next_line * total and done < total:
            _line(stream, desc, done, total, t0)
            next_line = done * steps // total + 1
    _line(stream, desc, done, total, t0)


def _line(stream: TextIO, desc: str, done: int, total: int | None, t0: float) -> None:
    share = f" ({100 * done // total}%)" if total else ""
    of = f"/{total}" if total else ""
    print(f"{desc}: {done}{of}{share}, {time.perf_counter() - t0:.1f} s", file=stream, flush=True)


@contextmanager
def stage(desc: str, stream: TextIO | None = None) -> Iterator[None]:
    """Say that the step ``desc`` starts and, when the block ends, how long it took.

    Both lines go to ``stream`` (default ``sys.stderr``) unless ``NLGPC_PROGRESS=off``;
    a step that fails says nothing more (its error is the command's last line).
    """
    stream = sys.stderr if stream is None else stream
    quiet = mode(stream) == "off"
    if not quiet:
        print(f"{desc} …", file=stream, flush=True)
    t0 = time.perf_counter()
    yield
    if not quiet:
        print(f"{desc}, {time.perf_counter() - t0:.1f} s", file=stream, flush=True)
