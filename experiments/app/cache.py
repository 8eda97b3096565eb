"""Runs this code has already made for this configuration, kept to be given again.

    with cache.enabled(Path(".cache/runs")):
        records = cache.cached("claims-task", [overrides, seeds], lambda: run(...))

A run is a pure function of its configuration, its seeds and the code, so ``make figures``
keeps each unit of work (a claims task, a paper run, a batch of bands, a figure's files)
under a key of its kind, its inputs and :func:`fingerprint` (the sources of ``nlgpc`` and
``experiments``, the YAML of ``configs/``, the versions of Python, zlib and
:data:`LIBRARIES`, the CPU): any edit or upgrade is a new key. It is off unless a caller
turns it on (:func:`enabled`: ``make figures`` does; ``make results`` and the regression
checks never read it). Each entry is one pickle written atomically; an unreadable one is
run again; entries stored while the code or a config changed are dropped at the block's
end. The current fingerprint and the :data:`KEEP` newest others are kept. Why not
``joblib.Memory``: docs/replication.md, "Libraries used, and what stays hand-written".
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import pickle
import platform
import shutil
import sys
import zlib
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from functools import cache
from pathlib import Path
from typing import Any, TypeVar

import nlgpc

from .io import CONFIGS, PACKAGE, atomic_write

log = logging.getLogger("nlgpc")

T = TypeVar("T")
KEEP = 2  # fingerprints kept besides the current one
# the libraries whose versions are part of the fingerprint (numbers, configs, figure bytes)
LIBRARIES = ("numpy", "scipy", "pandas", "omegaconf", "hydra-core", "matplotlib", "pillow")
_ACTIVE: ContextVar[Path | None] = ContextVar("nlgpc_cache", default=None)
_MISSING = object()
_COUNTS = {"hit": 0, "miss": 0}  # of the block :func:`enabled` opened last
_WRITTEN: list[Path] = []  # the entries that block stored


@contextmanager
def enabled(directory: Path | None) -> Iterator[None]:
    """Within the block, :func:`cached` reads and writes ``directory`` (None: off)."""
    token = _ACTIVE.set(None if directory is None else Path(directory))
    _COUNTS.update(hit=0, miss=0)
    _WRITTEN.clear()
    try:
        if directory is not None:
            try:
                Path(directory).mkdir(parents=True, exist_ok=True)
            except OSError as exc:  # unwritable: every unit runs, nothing is stored
                log.warning("cache: %s not usable (%s); running without it", directory, exc)
            _prune(Path(directory))
        yield
    finally:
        _ACTIVE.reset(token)
        if _WRITTEN and _fingerprint() != fingerprint():
            # the code or a config changed while it ran: what it stored may mix versions
            for path in _WRITTEN:
                path.unlink(missing_ok=True)
            log.warning(
                "cache: the code, a config or a library changed during the run; its %d "
                "entries were dropped",
                len(_WRITTEN),
            )
        _WRITTEN.clear()


def counts() -> tuple[int, int]:
    """``(given again, run)``: the units of work :func:`cached` and :func:`load` met."""
    return _COUNTS["hit"], _COUNTS["miss"]


def active() -> Path | None:
    """The directory :func:`enabled` set, or None when the cache is off."""
    return _ACTIVE.get()


@cache
def fingerprint() -> str:
    """sha256 of the code and configs a run depends on, the library versions and the CPU
    (kept for the process: :func:`enabled` checks at the end that it still holds)."""
    return _fingerprint()


def _fingerprint() -> str:
    """:func:`fingerprint` computed now (not the one kept for this process)."""
    from importlib.metadata import version

    h = hashlib.sha256()
    versions = [sys.version, zlib.ZLIB_RUNTIME_VERSION, *(version(p) for p in LIBRARIES)]
    h.update(repr([versions, _cpu()]).encode())
    for root, paths in sources():
        h.update(digest(paths, root).encode())
    return h.hexdigest()


KERNEL_SWITCHES = ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES", "NPY_ENABLE_CPU_FEATURES")
"""The environment variables that choose OpenBLAS's and numpy's kernels (``make regression
OTHER_CPU=1`` sets two): another value, other last bits."""


def _cpu() -> list[str]:
    """The machine as far as the numbers depend on it: the architecture, the CPU model
    (OpenBLAS picks its kernels by it), the CPU features numpy dispatches on and the
    :data:`KERNEL_SWITCHES` that override both."""
    out = [platform.machine(), *(f"{k}={os.environ.get(k, '')}" for k in KERNEL_SWITCHES)]
    try:
        info = Path("/proc/cpuinfo").read_text(encoding="utf-8", errors="replace")
        out += sorted({line.split(":", 1)[1].strip() for line in info.splitlines()
                       if line.startswith("model name")})  # fmt: skip
    except OSError:
        out.append(platform.processor())
    try:
        from numpy._core._multiarray_umath import __cpu_features__
    except ImportError:  # another numpy layout: the version and the model name stand
        return out
    return out + sorted(k for k, on in __cpu_features__.items() if on)


def sources() -> list[tuple[Path, list[Path]]]:
    """The files of :func:`fingerprint`, by root: ``nlgpc``'s and ``experiments``' sources
    (and the figures' style file) and ``configs/``'s YAML."""
    roots = [(Path(nlgpc.__file__).parent, "*.py"), (CONFIGS, "*.yaml")]
    roots += [(PACKAGE, pattern) for pattern in ("*.py", "*.mplstyle")]
    return [(root, sorted(root.rglob(pattern))) for root, pattern in roots]


def digest(paths: Iterable[Path], root: Path) -> str:
    """sha256 of the files ``paths``: their names relative to ``root`` and their bytes."""
    h = hashlib.sha256()
    for path in paths:
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        h.update(path.read_bytes() + b"\0")
    return h.hexdigest()


def key(kind: str, parts: Any) -> str:
    """The entry name of ``kind`` with inputs ``parts`` (JSON-able) under this code."""
    text = json.dumps([kind, parts], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _path(directory: Path, kind: str, parts: Any) -> Path:
    return directory / fingerprint()[:20] / kind / f"{key(kind, parts)}.pkl"


def load(kind: str, parts: Any) -> Any:
    """The stored value of ``(kind, parts)``, or :data:`MISSING` (off, absent or unreadable)."""
    directory = active()
    if directory is None:
        return _MISSING
    path = _path(directory, kind, parts)
    try:
        with path.open("rb") as f:
            value = pickle.load(f)
    except FileNotFoundError:
        value = _MISSING
    except Exception as exc:  # a damaged entry is run again, never trusted
        log.debug("cache: %s unreadable (%s); run again", path, exc)
        value = _MISSING
    _COUNTS["miss" if value is _MISSING else "hit"] += 1
    return value


def store(kind: str, parts: Any, value: Any) -> None:
    """Keep ``value`` under ``(kind, parts)`` when the cache is on; whole or not at all."""
    directory = active()
    if directory is None:
        return
    path = _path(directory, kind, parts)
    if not directory.is_dir():  # removed while a worker ran (a regression ending): never
        return  # made again, so nothing outlives its owner
    data = pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
    try:
        atomic_write(path, lambda p: p.write_bytes(data))
    except OSError as exc:  # e.g. another run pruned this fingerprint's folder: keep nothing
        log.debug("cache: %s not stored (%s)", path, exc)
        return
    _WRITTEN.append(path)


def cached(kind: str, parts: Any, compute: Callable[[], T]) -> T:
    """``compute()``, or the value it gave before for the same ``(kind, parts)`` and code."""
    value = load(kind, parts)
    if value is _MISSING:
        value = compute()
        store(kind, parts, value)
    return value


def cached_files(
    kind: str, parts: Any, directory: Path, draw: Callable[[], list[Path]]
) -> list[Path]:
    """``draw()`` (which writes files into ``directory`` and returns their paths), or, when
    it drew them before for the same ``(kind, parts)`` and code, the same bytes written
    again; a file that already holds them is left as it is (bytes and mtime)."""
    value = load(kind, parts)
    if value is _MISSING:
        paths = draw()
        store(kind, parts, file_bytes(paths))
        return paths
    return put_files(value, directory)


def file_bytes(paths: Iterable[Path]) -> list[tuple[str, bytes]]:
    """``(name, bytes)`` of each file: what :func:`put_files` writes back."""
    return [(Path(p).name, Path(p).read_bytes()) for p in paths]


def put_files(files: Iterable[tuple[str, bytes]], directory: Path) -> list[Path]:
    """Write :func:`file_bytes`' files into ``directory`` (atomically; one that already
    holds its bytes is left as it is, mtime too); their paths."""
    paths = []
    for name, data in files:
        path = Path(directory) / name
        if not path.is_file() or path.read_bytes() != data:
            atomic_write(path, lambda p, b=data: p.write_bytes(b))
        paths.append(path)
    return paths


def is_missing(value: Any) -> bool:
    """Whether :func:`load` found nothing."""
    return value is _MISSING


def _prune(directory: Path) -> None:
    """Remove the entries of all but the current and the :data:`KEEP` newest fingerprints."""
    if not directory.is_dir():
        return
    current = fingerprint()[:20]
    others = [p for p in directory.iterdir() if p.is_dir() and p.name != current]
    others.sort(key=lambda p: p.stat().st_mtime, reverse=True)
    for old in others[KEEP:]:
        shutil.rmtree(old, ignore_errors=True)
    (directory / current).mkdir(parents=True, exist_ok=True)
    os.utime(directory / current)
