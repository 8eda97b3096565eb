"""What the claims read from the products made before them, and the refusal when one is
missing.

The ``-map`` rows (C2d-map, C2e-map, C3d-map, C3e-map) re-read C2d/C2e and C3d/C3e with
GPC at the best tuning of the GPC tuning map (:mod:`experiments.studies.tuning_map`:
418 tunings of λ, N2, Nu, T, forgetting and orders, 20 seeds each). The claims read that
tuning from the map's own output, ``results/gpc_best_vs_nlgpc.csv``, never from a copy:
``make`` runs the tuning map before the claims (``make studies``, then ``make
figures``), and :func:`map_best_gpc` refuses with one line naming the file and the
command that makes it when the file is not there.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import pandas as pd

from ..app.io import RESULTS
from .keys import Settings

TUNING_MAP_BEST = "gpc_best_vs_nlgpc.csv"  # results/<this>: the tuning map's best per model
TUNING_MAP_COMMAND = "make studies (python -m experiments.studies.tuning_map)"
# results/gpc_best_vs_nlgpc.csv column → the setting it names, in the order the key sets them
MAP_COLUMNS = (
    ("gpc_lam", "controller.lam"),
    ("gpc_N2", "controller.N2"),
    ("gpc_Nu", "controller.Nu"),
    ("gpc_T", "controller.T"),
    ("gpc_orders", "controller.orders"),
    ("gpc_forgetting", "estimator.forgetting"),
)


class MissingProduct(SystemExit):
    """A file the claims read is missing or lacks what they need: one line that names the
    file and the command that makes it (a :class:`SystemExit`, so a command ends with that
    line, status 1, and no traceback)."""


def _setting(col: str, v: object) -> str | int | float:
    if col == "gpc_T":  # "1 -0.8" in the CSV, "[1,-0.8]" as an override
        return "[" + ",".join(f"{float(x):g}" for x in str(v).split()) + "]"
    if col in ("gpc_N2", "gpc_Nu"):
        return int(v)  # type: ignore[call-overload]
    return str(v) if col == "gpc_orders" else float(v)  # type: ignore[arg-type]


def map_best_gpc(models: tuple[str, ...], results_dir: Path = RESULTS) -> dict[str, Settings]:
    """Per model of ``models``: the GPC settings of the tuning map's best tuning, read
    from ``results_dir/gpc_best_vs_nlgpc.csv``.

    Raises
    ------
    MissingProduct
        The file is missing, or has no row (or more than one) for a model of ``models``.
    """
    path = Path(results_dir) / TUNING_MAP_BEST
    if not path.exists():
        raise MissingProduct(
            f"{path}: missing; the claims' -map rows read the tuning map's best GPC tuning "
            f"from it: run {TUNING_MAP_COMMAND} first"
        )
    return _read(tuple(models), str(path), path.stat().st_mtime_ns)


@cache
def _read(models: tuple[str, ...], path: str, mtime_ns: int) -> dict[str, Settings]:
    """The settings of :func:`map_best_gpc` (read once per file version)."""
    df = pd.read_csv(path)
    out = {}
    for model in models:
        rows = df[df["model"] == model].to_dict("records")
        if len(rows) != 1:
            raise MissingProduct(
                f"{path}: expected one row for {model}, found {len(rows)}: "
                f"run {TUNING_MAP_COMMAND} again"
            )
        out[model] = tuple((key, _setting(col, rows[0][col])) for col, key in MAP_COLUMNS)
    return out
