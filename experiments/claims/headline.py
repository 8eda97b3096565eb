"""Each claims row's headline verdict: its verdict under the joint primary reading of the text.

The verdict rule (:mod:`experiments.claims.verdict`) judges the project's default
reading (``claims.csv``'s ``verdict``). The headline (``claims.csv``'s ``headline``,
REPORT.md's table) is the row's verdict under the paper's primary reading of every
ledger entry at once (method §12.1; :func:`experiments.paper.grades.primary`): the
multiverse's joint readings (``results/multiverse.csv``, ``ledger`` = ``joint``, one per
combination of the tied entries' primary values;
:data:`experiments.studies.readings.JOINT_READINGS`):

- every combination gives one verdict: that is the headline;
- else ``depends``, and the reason names the values of each tied entry that changes a
  verdict by itself (two combinations equal but for it) with the verdicts they give
  (only a tie within one entry splits a headline; every combination holds every other
  entry at a primary value);
- the reason names the non-default values the joint reading uses on the row and, where
  the headline differs from the default reading's verdict, the defaults that verdict is taken at
  (the defaults the text does not make primary, with their grades).

A verdict under a ``contrary`` or ``convention`` value is never a headline where the
text supports another: the joint readings hold only primary values. Without joint rows
(an older multiverse) the headline is taken one entry at a time as before
(:func:`one_at_a_time_headlines`) and the reason says ``joint reading not run``. The
one-at-a-time rows stay the sensitivity analysis (``robust``).
"""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd

from ..paper.grades import DEFAULT_VALUE, READINGS, Reading, primary
from .robust import JOINT, one_at_a_time
from .verdict import FINDINGS, VERDICTS, true_cells

DEPENDS = "depends"
HEADLINE_COLUMNS = ["headline", "headline_reason"]  # claims.csv's columns after COLUMNS
HEADLINES = (*VERDICTS, *FINDINGS, DEPENDS)
"""Every legal headline: the verdict rule's verdicts, the findings' and ``depends``."""


NOT_RUN = "joint reading not run (make multiverse)"
AT = "defaults the text does not make primary:"  # the reason's list of replaced defaults


def parse_joint(option: str) -> tuple[str, tuple[tuple[str, str, str], ...]]:
    """``(name, ((entry, value, group), …))`` of a joint reading's option
    ``P1[A1 default on models 1–4; A4 future_x=zero; …]`` (``group`` ``""``: every plant)."""
    name, sep, rest = option.partition("[")
    if not sep or not rest.endswith("]"):
        raise ValueError(f"option: {option!r} is not a joint reading's (P1[A1 value; …])")
    out = []
    for part in (p for p in rest[:-1].split("; ") if p):
        head, _, group = part.partition(" on ")
        ev = head.split(" ")
        if len(ev) != 2:
            raise ValueError(f"option: {option!r}: each part must be 'ENTRY value [on group]'")
        out.append((ev[0], ev[1], group))
    return name, tuple(out)


def headlines(
    mv: pd.DataFrame, readings: Mapping[str, tuple[Reading, ...]] = READINGS
) -> dict[str, tuple[str, str]]:
    """Per claims row of the multiverse table ``mv``: ``(headline, reason)``.

    From the joint readings where ``mv`` has them (:func:`joint_headline`), else one
    entry at a time (:func:`one_at_a_time_headlines`, the reason says so).
    """
    one = one_at_a_time(mv)
    old = one_at_a_time_headlines(one, readings)
    joint = mv[mv["ledger"].astype(str) == JOINT]
    out: dict[str, tuple[str, str]] = {}
    for claim, (h, why) in old.items():
        rows = joint[joint["claim"] == claim]
        if rows.empty:
            out[claim] = (h, f"{NOT_RUN}; one entry at a time: {why}" if why else NOT_RUN)
            continue
        out[claim] = joint_headline(rows, one[one["claim"] == claim], readings)
    return out


def joint_headline(
    rows: pd.DataFrame,
    one: pd.DataFrame,
    readings: Mapping[str, tuple[Reading, ...]] = READINGS,
) -> tuple[str, str]:
    """``(headline, reason)`` of one claims row from its joint readings' rows ``rows``.

    ``one`` holds the row's one-at-a-time rows: an entry's value reaches the row where
    its one-at-a-time row is ``applied`` (a value with no such row is taken to reach it);
    the reason names only values that reach the row. A factor is an entry, or an entry on
    one plant group (``A10 on the CSTR``).
    """
    is_default = true_cells(one["default"])
    v0 = str(one.loc[is_default, "verdict"].iloc[0]) if is_default.any() else ""
    reached = {
        (str(r.ledger), str(r.option)): bool(a)
        for r, a in zip(one.itertuples(), true_cells(one["applied"]), strict=True)
    }

    def reaches(entry: str, value: str) -> bool:
        return value != DEFAULT_VALUE and reached.get((entry, value), True)

    combos = []
    for o, v in zip(rows["option"], rows["verdict"], strict=True):
        combos.append(({(e, g): val for e, val, g in parse_joint(str(o))[1]}, str(v)))
    axes = list(dict.fromkeys(a for c, _ in combos for a in c))
    values = {a: list(dict.fromkeys(c[a] for c, _ in combos)) for a in axes}

    def name(a: tuple[str, str]) -> str:
        return f"{a[0]} on {a[1]}" if a[1] else a[0]

    tied = [a for a in axes if len(values[a]) > 1 and any(reaches(a[0], v) for v in values[a])]
    fixed = [f"{a[0]} {values[a][0]}" for a in axes
             if len(values[a]) == 1 and reaches(a[0], values[a][0])]  # fmt: skip
    verdicts = list(dict.fromkeys(v for _, v in combos))
    uses = f"non-default values: {', '.join(fixed)}" if fixed else "no single non-default value"
    if len(verdicts) == 1:
        h = verdicts[0]
        ties = ", ".join(name(a) for a in tied)
        ties = (
            f"; all {len(combos)} combinations of the tied values of {ties} agree" if tied else ""
        )
        reason = f"joint primary reading ({uses}{ties}): {h}"
    else:
        h = DEPENDS
        parts = []
        for a in [a for a in axes if _splits(a, axes, combos)]:
            by = []
            for val in values[a]:
                got = list(dict.fromkeys(v for c, v in combos if c[a] == val))
                by.append(f"{val} → {' or '.join(got)}")
            parts.append(f"{name(a)} " + "; ".join(by))
        reason = f"joint primary readings disagree: {' | '.join(parts)} (joint with {uses})"
    if v0 and h != v0:
        rest = _rests_on(axes, values, reaches, readings)
        if rest:
            reason += f". The default reading's {v0} is taken at {AT} {rest}"
    return h, reason + "."


def _splits(a: tuple[str, str], axes: list[tuple[str, str]],
            combos: list[tuple[dict[tuple[str, str], str], str]]) -> bool:  # fmt: skip
    """Whether factor ``a`` alone changes a verdict: two combinations equal on every other
    factor and different on ``a`` give different verdicts."""
    seen: dict[tuple[str, ...], set[str]] = {}
    for c, v in combos:
        seen.setdefault(tuple(c[b] for b in axes if b != a), set()).add(v)
    return any(len(vs) > 1 for vs in seen.values())


def _rests_on(axes, values, reaches, readings) -> str:  # type: ignore[no-untyped-def]
    """The defaults the joint reading replaces on the row, with their grades."""
    out = []
    for e, _ in axes:
        if DEFAULT_VALUE in values[(e, _)] or not any(reaches(e, v) for v in values[(e, _)]):
            continue
        grade = next((r.support for r in readings.get(e, ()) if r.value == DEFAULT_VALUE), "?")
        out.append(f"{e} default ({grade})")
    return ", ".join(dict.fromkeys(out))


def one_at_a_time_headlines(
    mv: pd.DataFrame, readings: Mapping[str, tuple[Reading, ...]] = READINGS
) -> dict[str, tuple[str, str]]:
    """Per claims row: ``(headline, reason)`` one entry at a time (the fallback).

    ``reason`` is empty where the headline is the default reading's verdict and no
    entry's primary reading differs from the default for the row.
    """
    is_default = true_cells(mv["default"])
    base = mv[is_default].drop_duplicates("claim").set_index("claim")["verdict"]
    alt = mv[~is_default]
    applied = true_cells(alt["applied"]).to_numpy()
    reached = alt[applied]
    out: dict[str, tuple[str, str]] = {}
    for claim, v0 in base.items():
        rows = reached[reached["claim"] == claim]
        got: list[tuple[str, str, str]] = []  # (entry, value, verdict)
        for entry, values in readings.items():
            here = rows[rows["ledger"] == entry].set_index("option")["verdict"]
            cands = [r for r in values if r.value == DEFAULT_VALUE or r.value in here.index]
            if not any(r.value == DEFAULT_VALUE for r in cands):
                raise ValueError(f"readings {entry}: no {DEFAULT_VALUE!r} value")
            chosen = primary(cands)
            if chosen == (DEFAULT_VALUE,):
                continue
            for value in chosen:
                got.append((entry, value, str(v0) if value == DEFAULT_VALUE else str(here[value])))
        out[str(claim)] = _decide(str(v0), got)
    return out


def _decide(v0: str, got: list[tuple[str, str, str]]) -> tuple[str, str]:
    """The headline and its reason from the default verdict ``v0`` and the verdicts
    ``got`` (``(entry, value, verdict)``) under the primary values of the entries whose
    primary reading is not the default alone.

    An entry whose primary values include the default and all give ``v0`` changes
    nothing: it is named only in a split headline, after ``v0``'s values, as "every
    primary value of …". The others are named value by value, grouped by verdict.
    """
    entries = list(dict.fromkeys(e for e, _, _ in got))
    silent = [
        e
        for e in entries
        if all(v == v0 for ee, _, v in got if ee == e)
        and any(val == DEFAULT_VALUE for ee, val, _ in got if ee == e)
    ]
    named = [g for g in got if g[0] not in silent]
    verdicts = list(dict.fromkeys(v for _, _, v in got))
    if not named:
        return v0, ""
    groups: dict[str, list[str]] = {}
    for e, val, v in named:
        groups.setdefault(v, []).append(f"{e} {val}")
    if len(verdicts) > 1 and silent:
        groups.setdefault(v0, []).append(f"every primary value of {', '.join(silent)}")
    text = "; ".join(f"{v} under {', '.join(who)}" for v, who in groups.items())
    involved = {e for e, _, _ in named} | (set(silent) if len(verdicts) > 1 else set())
    joint = (
        " (one entry at a time, the others at the default; the joint reading is not run)"
        if len(involved) > 1
        else ""
    )
    if len(verdicts) == 1:
        return verdicts[0], f"the primary readings agree: {text}{joint}."
    return DEPENDS, f"the primary readings disagree: {text}{joint}."


def apply_headlines(table: pd.DataFrame, mv: pd.DataFrame | None) -> pd.DataFrame:
    """``table`` (claims.csv's rows) with ``headline`` and ``headline_reason`` from ``mv``.

    Without a multiverse the headline is the default's verdict, its reason says so.
    """
    out = table.copy()
    if mv is None or mv.empty:
        out[HEADLINE_COLUMNS[0]] = out["verdict"]
        out[HEADLINE_COLUMNS[1]] = "the multiverse has not been run (make multiverse)"
        return out
    heads = headlines(mv)
    col, why = [], []
    for claim, verdict in zip(out["claim"], out["verdict"], strict=True):
        if claim not in heads:
            col.append(verdict)
            why.append("not a row of the multiverse (make multiverse)")
            continue
        h, reason = heads[claim]
        col.append(h)
        why.append(reason)
    bad = sorted(set(col) - set(HEADLINES))
    if bad:
        raise ValueError(f"headline: {bad} not among {list(HEADLINES)}")
    out[HEADLINE_COLUMNS[0]] = col
    out[HEADLINE_COLUMNS[1]] = why
    return out
