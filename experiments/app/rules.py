"""The rules between results files: counts that must agree, lengths that must match.

Each raises :class:`~experiments.app.csvfile.BadFile` naming the file, row and column that
disagree (what a schema cannot see): a summary row of ``claims.csv`` has as ``n_pass`` its
counted sub-claims that are reproduced; a row with per-run values has as ``n`` its rows in
``claims_per_seed.csv`` and, for a plain comparison threshold (``> 1``, ``in [0.80,
1.25]``, ``stable and <= 0.0887``, ``unstable or > 1``), as ``n_pass`` those that meet it;
a trajectory has the run's ``samples_run`` rows (the config's ``samples`` unless it
stopped).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .csvfile import BadFile, read_csv

SUMMARY = "counted sub-claims"  # the rule of a claim's summary row
REPRODUCED = "reproduced"
_OPS = {">": np.greater, ">=": np.greater_equal, "<": np.less, "<=": np.less_equal}
_RANGE = re.compile(r"in \[([-\d.eE+]+), ([-\d.eE+]+)\]")
_COMPARE = re.compile(r"(stable and |unstable or )?(>=|<=|>|<) [-\d.eE+]+")


def _where(i: int, column: str) -> str:
    return f"row {i + 1} (line {i + 2}), column {column}"


def _true(v: object) -> bool:
    return str(v).strip().lower() in ("true", "1")


def passes(threshold: str, value: float, values: np.ndarray, stable: np.ndarray) -> int | None:
    """How many per-run ``values`` meet ``threshold`` (None: not a plain comparison)."""
    m = _RANGE.fullmatch(threshold)
    if m:
        return int(((values >= float(m[1])) & (values <= float(m[2]))).sum())
    m = _COMPARE.fullmatch(threshold)
    if m is None:
        return None
    base = _OPS[m[2]](values, value)
    if m[1] == "stable and ":
        base = stable & base
    elif m[1] == "unstable or ":
        base = ~stable | base
    return int(base.sum())


def check_claims(claims_path: Path, per_seed_path: Path | None = None) -> None:
    """:class:`BadFile` unless ``claims.csv``'s counts agree with its rows and per-run rows."""
    claims = read_csv(claims_path, ("claim", "rule", "n", "n_pass", "verdict", "counted"))
    ids = claims["claim"].astype(str)
    for i, r in enumerate(claims.itertuples(index=False)):
        if r.rule != SUMMARY:
            continue
        subs = claims[ids.str.startswith(str(r.claim)) & (claims["rule"] != SUMMARY)]
        want = sum(
            _true(c) and v == REPRODUCED for c, v in zip(subs.counted, subs.verdict, strict=True)
        )
        if int(r.n_pass) != want:
            raise BadFile(
                claims_path,
                f"{_where(i, 'n_pass')}: {r.n_pass}, but {want} of {r.claim}'s counted "
                "sub-claims are reproduced",
            )
    if per_seed_path is None or not Path(per_seed_path).exists():
        return
    per = read_csv(per_seed_path, ("claim", "run", "value", "stable"), rows=False)
    groups = {str(k): g for k, g in per.groupby("claim", sort=False)}
    for i, r in enumerate(claims.itertuples(index=False)):
        g = groups.get(str(r.claim))
        if g is None or r.rule == SUMMARY:
            continue
        if int(r.n) != len(g):
            raise BadFile(
                claims_path,
                f"{_where(i, 'n')}: {r.n}, but {per_seed_path} has {len(g)} rows of {r.claim}",
            )
        if r.rule != "fraction" or "threshold" not in claims.columns:
            continue
        stable = g["stable"].map(_true).to_numpy(bool)
        got = passes(str(r.threshold), float(r.threshold_value), g["value"].to_numpy(float), stable)
        if got is not None and got != int(r.n_pass):
            raise BadFile(
                claims_path,
                f"{_where(i, 'n_pass')}: {r.n_pass}, but {got} of {r.claim}'s {len(g)} rows "
                f"in {per_seed_path} meet {r.threshold}",
            )


def check_trajectory_length(
    path: Path, rows: int, samples: object, config_path: Path, metrics: Mapping[str, object]
) -> None:
    """:class:`BadFile` unless a trajectory of ``rows`` rows is its whole run.

    ``samples`` is the run's config's (read from ``config_path``), ``metrics`` the run's
    row of ``metrics.csv`` (the first seed's for an ``n_seeds`` run, whose trajectory
    is the first seed's).
    """
    if not isinstance(samples, int) or isinstance(samples, bool):
        raise BadFile(config_path, f"samples: {samples!r} is not a whole number of samples")
    stopped = int(float(metrics.get("unstable_at", -1))) >= 0  # type: ignore[arg-type]
    run = metrics.get("samples_run")
    want = int(float(run)) if run is not None and stopped else samples  # type: ignore[arg-type]
    if rows != want:
        why = f"the run stopped at {want}" if stopped else f"{config_path} has samples = {samples}"
        cut = " (truncated: the file was cut short?)" if rows < want else ""
        raise BadFile(path, f"{rows} rows, but {why}{cut}")
