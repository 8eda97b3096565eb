"""One BLAS thread for a block of code (the yardsticks' solvers).

SLSQP and L-BFGS-B call OpenBLAS, whose thread pool made them up to 10x slower on a
loaded 2-core machine, and whose result can depend on the thread count
(:mod:`experiments.studies.yardsticks`).
"""

from __future__ import annotations

import contextlib
import ctypes
import itertools
from collections.abc import Iterator
from pathlib import Path


def _openblas_controls() -> list[tuple[ctypes._CFuncPtr, ctypes._CFuncPtr]]:
    """``(get, set)`` thread-count functions of every OpenBLAS loaded in this process.

    numpy and scipy each bundle one; they are found in ``/proc/self/maps`` (Linux). None
    found (another platform, another BLAS): an empty list.
    """
    try:
        maps = Path("/proc/self/maps").read_text(encoding="utf-8")
    except OSError:
        return []
    paths = sorted(
        {
            p
            for line in maps.splitlines()
            if "openblas" in line.lower() and (p := line.split()[-1]).startswith("/")
        }
    )
    out = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for prefix, suffix in itertools.product(("scipy_openblas", "openblas"), ("64_", "")):
            name = f"{prefix}_{{}}_num_threads{suffix}"
            get = getattr(lib, name.format("get"), None)
            put = getattr(lib, name.format("set"), None)
            if get is not None and put is not None:
                get.restype = ctypes.c_int
                put.argtypes = [ctypes.c_int]
                out.append((get, put))
                break
    return out


@contextlib.contextmanager
def one_blas_thread() -> Iterator[int]:
    """Run the block with every loaded OpenBLAS on one thread; restore the counts after.

    Yields the number of BLAS libraries set (0: none found, nothing changed).
    """
    controls = _openblas_controls()
    before = [int(get()) for get, _ in controls]
    for _, put in controls:
        put(1)
    try:
        yield len(controls)
    finally:
        for (_, put), n in zip(controls, before, strict=True):
            put(n)
