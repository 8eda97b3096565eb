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
"""The solver's own record of how a stage ended (yardsticks_limit.csv): another count or
message is no change of the limit; only a value lost (one side empty) counts."""
MACHINE = ("solve_ms_median", "solve_ms_max")
"""NMPC's per-step CPU times (yardsticks.csv): the machine's and its load's, not the
code's; like the :data:`TRAIL`, only a value lost (one side empty) counts. The solve
counts (``solves``) keep the regression's tolerance, and so does the cap count of the
local NMPC (one warm start per step); see :data:`MULTISTART_TRAIL`."""
MULTISTART_TRAIL = ("solves_capped",)
"""On a multistart NMPC's rows (``nmpc_multistart*``), how many of its seeded random
starts stopped at IPOPT's iteration cap: a solver's path like the limit's :data:`TRAIL`
(as on another x86-64 CPU, OpenBLAS's Nehalem kernels: 2 → 3 of 12 784 solves on
model 4 at N = 20, every IAE equal to 1e-6); only a value lost counts."""
STAGE_VALUES = ("smoothed", "iae")
"""A stage's objective and exact IAE (yardsticks_limit.csv): the path to the limit."""
SPLIT = ("median_iae_post_high", "median_iae_post_low")
"""The post-start-up IAE split between the setpoints' high and low segments."""
OTHER_WINDOW = {"post": ("median_iae_whole",), "whole": ("median_iae_post",)}
"""A limit's IAE of the window it does not minimise (by :data:`LIMITS`' window)."""


def yardsticks_path(rel: str, diff: pd.DataFrame, committed: pd.DataFrame) -> np.ndarray:
    """The moved cells of a yardsticks file that the limit's solver does not pin down.

    Each limit minimises one IAE (``optimal``: the post-start-up IAE, ``optimal_whole``:
    the whole run's) from a start by a local solver; on another CPU or BLAS its iterates
    differ in the last bits and it ends at another point of the same flat valley: the
    IAE it minimises agrees to the regression's 1e-6, what it leaves free does not.
    Those cells are its *path*: bit for bit on one machine, to :data:`PATH_RTOL` across
    machines (docs/data.md):

    - on a limit's row of yardsticks.csv, the :data:`SPLIT` and the
      :data:`OTHER_WINDOW`'s IAE; on ``optimal_whole``'s row also every ratio (each is
      of its post-start-up IAE, which it leaves free);
    - on every row, the ratio to the split of ``optimal`` (``ratio_to_optimal_high``,
      ``_low``);
    - in yardsticks_limit.csv, each stage's :data:`STAGE_VALUES` and :data:`TRAIL`;
    - on ``optimal``'s row, its whole-run IAE over the whole-run limit's
      (``ratio_whole_to_optimal_whole``: of its other window);
    - on NMPC's rows, the solve times :data:`MACHINE` (not the code's: never compared,
      only a value lost counts), and on a multistart NMPC's rows the count of random
      starts stopped at the iteration cap (:data:`MULTISTART_TRAIL`, as the trail).

    Every other cell stays at the regression's tolerance: the IAE a limit minimises,
    each controller's ratio to it, a limit's replay error, which start was best, and a
    row one side lacks.
    """
    metric = diff["metric"]
    if rel == "yardsticks_limit.csv":
        return metric.isin([*STAGE_VALUES, *TRAIL]).to_numpy(dtype=bool)
    controller = diff["name"].map(committed.set_index(KEY)["controller"])
    window = controller.map(LIMITS)  # NaN on a controller's row
    free = metric.isin(SPLIT) & window.notna()
    for w, columns in OTHER_WINDOW.items():
        free |= (window == w) & metric.isin(columns)
    free |= (window == "whole") & metric.str.startswith("ratio_to_")
    # optimal's whole-run IAE is its other window: so is its ratio to the whole-run limit
    free |= (window == "post") & metric.str.startswith("ratio_whole_to_optimal_whole")
    free |= metric.isin(["ratio_to_optimal_high", "ratio_to_optimal_low"])
    free |= metric.isin(MACHINE)
    free |= controller.astype(str).str.startswith("nmpc_multistart") & metric.isin(MULTISTART_TRAIL)
    return free.to_numpy(dtype=bool)


def _missing(v: object) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v)) or str(v).strip() in ("", "nan")


def rejudge(diff: pd.DataFrame, path: np.ndarray) -> pd.DataFrame:
    """``diff`` with ``beyond`` judged again on its ``path`` cells: a number beyond
    :data:`PATH_RTOL` plus :data:`PATH_ATOL`, a :data:`TRAIL` entry only when one side is
    empty; a ``path`` column says which cells were judged so."""
    out = diff.assign(path=path)
    for i in np.flatnonzero(path):
        old, new = out.at[i, "old"], out.at[i, "new"]
        if out.at[i, "metric"] == ROW:
            continue  # a row one side lacks: always beyond
        if out.at[i, "metric"] in (*TRAIL, *MACHINE, *MULTISTART_TRAIL):
            out.at[i, "beyond"] = _missing(old) != _missing(new)
            continue
        try:
            a, b = float(old), float(new)
        except (TypeError, ValueError):
            continue  # text where a number belongs: as judged
        if math.isfinite(a) and math.isfinite(b):
            out.at[i, "beyond"] = not abs(b - a) <= PATH_ATOL + PATH_RTOL * abs(a)
    return out
