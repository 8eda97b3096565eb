"""What a local solver pins down, and what it leaves to its path: the looser comparison
of the yardsticks' limits across machines (docs/data.md, "The limit's path").

:func:`yardsticks_path` names the moved cells of a yardsticks diff that are the limit
solver's path; :func:`rejudge` judges those again, to :data:`PATH_RTOL` plus
:data:`PATH_ATOL` (the solver's :data:`TRAIL` not at all). Every other cell keeps the
regression's tolerance (:mod:`experiments.checks.diff`).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..studies.yardsticks_limit import LIMITS, ZERO_IAE
from .diff import KEY, ROW

PATH_RTOL = 1e-2
"""The tolerance of a limit's path quantities (:func:`yardsticks_path`), relative."""
PATH_ATOL = ZERO_IAE
"""… and absolute: the study's ``ZERO_IAE``, below which an IAE is zero to the solver."""
TRAIL = ("status", "message", "nit", "nfev")
"""The solver's own record of how it ended (yardsticks_limit.csv): never beyond tolerance."""


def yardsticks_path(rel: str, diff: pd.DataFrame, committed: pd.DataFrame) -> np.ndarray:
    """The moved cells of a yardsticks file that the limit's solver does not pin down.

    Each limit minimises one IAE (``optimal``: the post-start-up IAE, ``optimal_whole``:
    the whole run's) from a start by a local solver; on another CPU or BLAS its iterates
    differ in the last bits and it ends at another point of the same flat valley: the
    IAE it minimises agrees to the regression's 1e-6, what it leaves free does not (the
    split of that IAE between the high and low setpoints, the other window's IAE, every
    ratio to those, the whole solver trail). Those are its *path*: bit for bit on one
    machine, to :data:`PATH_RTOL` across machines (docs/data.md). Every other cell,
    among them each controller's ratio to the limit, stays at the regression's
    tolerance.
    """
    if rel == "yardsticks_limit.csv":  # the stages of each solve: all of it is the path
        return np.ones(len(diff), dtype=bool)
    own = {name: f"median_iae_{window}" for name, window in LIMITS.items()}
    controller = diff["name"].map(committed.set_index(KEY)["controller"])
    free = controller.isin(list(own)) & (diff["metric"] != controller.map(own))
    split = diff["metric"].isin(["ratio_to_optimal_high", "ratio_to_optimal_low"])
    return (free | split).to_numpy(dtype=bool)


def rejudge(diff: pd.DataFrame, path: np.ndarray) -> pd.DataFrame:
    """``diff`` with ``beyond`` judged again on its ``path`` cells: a number beyond
    :data:`PATH_RTOL` plus :data:`PATH_ATOL`, a :data:`TRAIL` entry never; a ``path``
    column says which cells were judged so."""
    out = diff.assign(path=path)
    for i in np.flatnonzero(path):
        old, new = out.at[i, "old"], out.at[i, "new"]
        if out.at[i, "metric"] in TRAIL or out.at[i, "metric"] == ROW:
            out.at[i, "beyond"] = out.at[i, "metric"] == ROW  # a missing row still counts
            continue
        try:
            a, b = float(old), float(new)
        except (TypeError, ValueError):
            continue  # text where a number belongs: as judged
        if math.isfinite(a) and math.isfinite(b):
            out.at[i, "beyond"] = not abs(b - a) <= PATH_ATOL + PATH_RTOL * abs(a)
    return out
