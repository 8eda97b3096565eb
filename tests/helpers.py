"""Small helpers the tests share (not oracles: see tests/oracles.py for those)."""

from __future__ import annotations

import numpy as np

ONE = np.ones(1, dtype=bool)  # the one member of a batch of one, active


def attach(ctl, samples: int, S: int = 1) -> tuple[np.ndarray, np.ndarray, int]:  # type: ignore[no-untyped-def]
    """Loop buffers ``(length, S)`` at rest (zeros), the controller started on them.

    Returns ``(y, u, pad)``: time t sits at index ``pad + t``.
    """
    L = ctl.pad_needed + samples + 1
    y, u = np.zeros((L, S)), np.zeros((L, S))
    ctl.start(y, u)
    return y, u, ctl.pad_needed
