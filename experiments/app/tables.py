"""One schema per results CSV: the types, allowed values and non-null columns of each file.

    problem = schema_problem(Path("results/claims.csv"), df)   # None, or what is wrong
    # "row 12 (line 13), column verdict: 'banana' is not one of reproduced, partly, ..."

:func:`experiments.app.csvfile.read_csv` calls :func:`schema_problem` on every file it
reads. The schema is picked by the file's name (:func:`schema_for`), or its folder for
``sweeps/``, ``trajectories/``, ``bands/``; a file of no known name is not checked. A
schema checks the columns a file has; which must be there is the reader's to say. The
:mod:`pandera` schemas are built on first use (``import pandera`` costs ~0.35 s) and only
check: the frame is returned unchanged. The allowed values repeat the project's constants
as literals so this module imports nothing of the project; a test keeps them equal.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

VERDICTS = (
    "reproduced",
    "partly",
    "not reproduced",
    "not testable",
    "finding: systematic",
    "finding: not systematic",
    "finding: holds",
    "finding: does not hold",
)
"""``experiments.claims.verdict``: VERDICTS + FINDINGS."""
KINDS = ("summary", "claim", "finding")
RULES = ("fraction", "counted sub-claims", "sign test", "all runs")
RUN_STATUSES = (
    "ok",
    "unstable",
    "estimator",
    "frozen",
    "saturated",
    "unsettled",
    "offset",
    "failed",
    "error",
)
"""``nlgpc.metrics.STATUSES`` and a failed job's (``experiments.app.sweep``)."""
CAUSE_VERDICTS = ("shown", "not shown")
CAUSE_STATUSES = ("supported", "partly", "refuted", "open")
GRADES = ("stated", "implied", "figure", "convention", "contrary")


@dataclass(frozen=True)
class Col:
    """One column's schema: its kind, whether it may be empty, its allowed values."""

    kind: str  # "str", "float" (NaN and ±inf allowed when nullable), "int", "bool"
    nullable: bool = False
    isin: tuple[Any, ...] | None = None
    ge: float | None = None


S, S0 = Col("str"), Col("str", nullable=True)
F, F0 = Col("float"), Col("float", nullable=True)
I, N = Col("int"), Col("int", ge=0)  # N: a count
B = Col("bool")


def _one_of(values: tuple[str, ...], nullable: bool = False) -> Col:
    return Col("str", nullable=nullable, isin=values)


_CLAIM = {"claim": S, "kind": _one_of(KINDS), "n": N, "n_pass": N, "verdict": _one_of(VERDICTS)}
SPECS: dict[str, dict[str, Col]] = {
    "claims.csv": {
        **_CLAIM,
        "statement": S,
        "median": F0,
        "threshold": S,
        "threshold_value": F0,
        "rule": _one_of(RULES),
        "counted": B,
        "deterministic": B,
        "borderline": B,
        "reason": S0,
    },
    "claims_by_level.csv": {"claim": S, "level": I, "median": F0, "n": N, "n_pass": N},
    "claims_per_seed.csv": {"claim": S, "run": N, "value": F0, "stable": B},
    "multiverse.csv": {
        **_CLAIM,
        "ledger": S,
        "option": S,
        "counted": B,
        "median": F0,
        "default": B,
        "applied": B,
        "seeds": N,
    },
    "metrics.csv": {
        "name": S,
        "plant": S,
        "controller": S,
        "seed": I,
        "iae": F0,
        "max_abs_offset": F0,
        "unstable_at": I,
        "samples_run": N,
        "status": _one_of(RUN_STATUSES),
        "reason": S0,
    },
    "run_statuses.csv": {"run": S, "status": _one_of(RUN_STATUSES), "seeds": N, "which": S0},
    "constraints.csv": {
        "study": S,
        "case": S,
        "seed": I,
        "iae": F0,
        "status": _one_of(RUN_STATUSES),
    },
    "causes.csv": {
        "cause": S,
        "explains": S,
        "statement": S,
        "seeds": N,
        "verdict": _one_of(CAUSE_VERDICTS),
        "status": _one_of(CAUSE_STATUSES),
        "citation": S,
    },
    "ledger.csv": {"id": S, "value": S, "support": _one_of(GRADES), "primary": B},
    "disturbances.csv": {
        "scenario": S,
        "model": S,
        "controller": S,
        "seeds": N,
        "unstable_frac": F0,
    },
    "gpc_tuning_map.csv": {
        "model": S,
        "N2": N,
        "Nu": N,
        "forgetting": F,
        "lam": F,
        "seeds": N,
        "unstable_frac": F,
        "median_iae_post": F0,
        "median_offset_post": F0,
    },
    "gpc_tuning_frontier.csv": {
        "model": S,
        "max_unstable_frac": F,
        "N2": N,
        "Nu": N,
        "lam": F,
        "unstable_frac": F,
        "median_iae_post": F0,
    },
    "gpc_best_vs_nlgpc.csv": {
        "model": S,
        "median_iae_ratio_nlgpc_gpc": F0,
        "nlgpc_median_iae_post": F0,
        "nlgpc_unstable_frac": F,
    },
    "gpc_order_selection.csv": {"plant": S, "nA": N, "nB": N, "score": F0, "selected": B},
    "yardsticks.csv": {
        "model": S,
        "noise": B,
        "noise_var": F,
        "controller": S,
        "seeds": N,
        "unstable_frac": F,
        "median_iae_post": F0,
    },
    "yardsticks_limit.csv": {
        "model": S,
        "controller": S,
        "start": S,
        "stage": N,
        "best": B,
        "iae": F0,
        "status": F0,
    },
    "limit_bounds.csv": {"model": S, "window": S, "method": S, "upper": F0, "certified": B},
    "summary.csv": {  # a sweep's (experiments.app.collect): a job not run yet has a status
        "status": _one_of((*RUN_STATUSES, "incomplete", "not started")),
        "iae": F0,
    },
    "trajectory": {"t": N, "w": F0, "y": F0, "u": F0, "x": F0, "x_dev": F0},
    "bands": {
        "t": N,
        "w": F0,
        "n_running": N,
        **{f"{v}_q{q}": F0 for v in ("y", "u") for q in (10, 50, 90)},
    },
    "sweep": {
        "seed": I,
        "status": _one_of(RUN_STATUSES),
        "status_nlgpc": _one_of(RUN_STATUSES),
        "status_gpc": _one_of(RUN_STATUSES),
    },
}
"""The schema of each results file (by name, or family: ``trajectory``, ``bands``,
``sweep``): the columns, where present, that readers rely on. Other columns are not
checked."""
FAMILIES = {"sweeps": "sweep", "trajectories": "trajectory", "bands": "bands"}
"""A folder of ``results/`` whose every CSV has one schema."""
RUN_FILES = {"trajectory.csv": "trajectory", "bands.csv": "bands", "summary.csv": "summary.csv"}
"""A run folder's files (``metrics.csv`` is the results' ``metrics.csv``)."""


def schema_for(path: Path | str) -> str | None:
    """The name of ``path``'s schema in :data:`SPECS`, or None (a file of no known name).

    A run folder's file by its name first (a run folder may be called ``bands``), then a
    results file by its name, then a family by its folder."""
    p = Path(path)
    if p.name in RUN_FILES:
        return RUN_FILES[p.name]
    if p.name in SPECS:
        return p.name
    return FAMILIES.get(p.parent.name)


def schema_problem(path: Path | str, df: pd.DataFrame) -> str | None:
    """What is wrong with ``df`` (read from ``path``) by its schema; None if nothing.

    The first failing cell, in the file's order: ``row R (line L), column C: what``;
    a missing column is ``column C missing``.
    """
    name = schema_for(path)
    if name is None:
        return None
    spec = SPECS[name]
    import pandera.errors  # here, not at the top: 0.35 s a command that reads no CSV saves

    try:
        _schema(name).validate(df, lazy=True)
    except pandera.errors.SchemaErrors as e:
        return _first_failure(e.failure_cases, spec)
    return _count_problem(df) if {"n", "n_pass"} <= set(df.columns) else None


def _count_problem(df: pd.DataFrame) -> str | None:
    """The rule ``n_pass <= n`` (a pass count is a count of the ``n`` runs or sub-claims)."""
    over = (df["n_pass"] > df["n"]).to_numpy()
    if not over.any():
        return None
    i = int(over.argmax())
    n_pass, n = df["n_pass"].iloc[i], df["n"].iloc[i]
    return f"row {i + 1} (line {i + 2}), column n_pass: {n_pass} is more than n = {n}"


@functools.cache
def _schema(name: str) -> Any:
    """The pandera schema of :data:`SPECS` ``[name]`` (built once)."""
    import pandera.pandas as pa

    columns = {}
    for c, col in SPECS[name].items():
        checks = []
        if col.isin is not None:
            checks.append(pa.Check.isin(list(col.isin), error="isin"))
        if col.kind == "bool":
            checks.append(pa.Check.isin([True, False, "True", "False"], error="bool"))
        if col.kind in ("int", "float"):
            checks.append(pa.Check(_is_number, error=col.kind))
        if col.kind == "int":
            checks.append(pa.Check(_is_integral, error="int"))
        if col.ge is not None:
            checks.append(pa.Check(lambda s, lo=col.ge: _numbers(s).fillna(lo) >= lo, error="ge"))
        columns[c] = pa.Column(nullable=col.nullable, checks=checks, required=False, coerce=False)
    return pa.DataFrameSchema(columns)


def _numbers(s: pd.Series) -> pd.Series:
    """``s`` as floats, NaN where a value is not a number (a bool is not one)."""
    if pd.api.types.is_bool_dtype(s):
        return pd.Series(float("nan"), index=s.index)
    return pd.to_numeric(s.map(lambda v: None if isinstance(v, bool) else v), errors="coerce")


def _is_number(s: pd.Series) -> pd.Series:
    """Each value a number (NaN/inf included; a null is the nullable flag's business)."""
    if pd.api.types.is_numeric_dtype(s) and not pd.api.types.is_bool_dtype(s):
        return pd.Series(True, index=s.index)
    return _numbers(s).notna() | s.isna()


def _is_integral(s: pd.Series) -> pd.Series:
    """Each value a whole number (or empty)."""
    if pd.api.types.is_integer_dtype(s) and not pd.api.types.is_bool_dtype(s):
        return pd.Series(True, index=s.index)
    f = _numbers(s)
    whole = f.where(f.abs() != float("inf")).pipe(lambda x: x == x.round())
    return whole | s.isna()


def _first_failure(cases: pd.DataFrame, spec: dict[str, Col]) -> str:
    """The one line for the first failing cell of pandera's ``failure_cases``."""
    cases = cases.assign(_row=pd.to_numeric(cases["index"], errors="coerce"))
    first = cases.sort_values("_row", kind="stable", na_position="first").iloc[0]
    column, check = str(first["column"]), str(first["check"])
    value = first["failure_case"]
    value = value.item() if hasattr(value, "item") else value  # a numpy scalar: as written
    if pd.isna(first["_row"]):
        return f"column {column}: {check}"
    row = int(first["_row"]) + 1
    where = f"row {row} (line {row + 1}), column {column}"
    col = spec.get(column)
    plain = {"bool": "True or False", "float": "a number", "int": "an integer"}
    if check == "not_nullable":
        return f"{where}: empty; a value is required"
    if check == "isin" and col is not None and col.isin is not None:
        return f"{where}: {value!r} is not one of {', '.join(map(str, col.isin))}"
    if check in plain:
        return f"{where}: {value!r} is not {plain[check]}"
    if check == "ge" and col is not None:
        return f"{where}: {value!r} is below {col.ge:g} (a count)"
    return f"{where}: {value!r} fails {check}"
