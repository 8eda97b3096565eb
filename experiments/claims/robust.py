"""Each claims row's robustness label, computed from the multiverse (``results/multiverse.csv``).

The label (``claims.csv``'s ``robust`` column) is ``robust`` when no reading of the
multiverse — a ledger switch (A1 …) or an analysis choice (X1 …, method §11.1) —
changes the row's verdict, and otherwise lists every reading that does and the
verdict it gives, in the multiverse's order::

    A14 root_rule=nearest → reproduced; X4 floor=zero → partly

A summary row's label is the union of its own flips and its counted rows'
(:func:`labels`): ``A2 period=100 → partly (via C1a not reproduced)`` names a
reading that moves C1a though C1 stays ``partly``.
A row the multiverse has not judged, or whose default verdict there differs from
the table's own (the multiverse is older than the table), is labelled
``unknown: …`` with the reason; ``make multiverse`` writes the labels afresh
(``make multiverse`` relabels ``claims.csv`` after the study runs:
:func:`experiments.claims.assemble.relabel`).
The joint primary readings (``ledger`` :data:`JOINT`: every entry at once, the
headline's, :mod:`experiments.claims.headline`) are not one reading each: they take no
part in the label (:func:`one_at_a_time`).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .verdict import true_cells

ROBUST = "robust"
ARROW = "→"
NOT_RUN = "unknown: the multiverse has not been run (make multiverse)"


JOINT = "joint"  # multiverse.csv's ``ledger`` of the joint primary readings


def one_at_a_time(mv: pd.DataFrame) -> pd.DataFrame:
    """The multiverse's rows without the joint readings (one reading at a time)."""
    return mv[mv["ledger"].astype(str) != JOINT]


def counted_rows(mv: pd.DataFrame, summary: str) -> list[str]:
    """The counted sub-rows of the summary row ``summary`` (``C1`` → ``C1a``, ``C1b``, …),
    in the table's order: the rows its verdict combines."""
    rows = mv.drop_duplicates("claim")
    subs = rows[
        (rows["kind"] != SUMMARY_KIND)
        & true_cells(rows["counted"])
        & rows["claim"].astype(str).str.startswith(summary)
        & (rows["claim"].astype(str).str.len() == len(summary) + 1)
    ]
    return [str(c) for c in subs["claim"]]


SUMMARY_KIND = "summary"  # the ``kind`` of a claim's summary row
VIA = " (via "  # a summary's label: the counted rows a reading moves, after its verdict


def labels(mv: pd.DataFrame) -> dict[str, tuple[str, str]]:
    """Per claims row of the multiverse table: ``(default verdict, label)``.

    A summary row's label is the union of its own flips and its counted rows' flips: a
    reading that moves a counted row is named even where the summary's verdict stays,
    ``A2 period=100 → partly (via C1a not reproduced)``, so a summary is ``robust`` only
    when none of its counted rows moves.
    """
    mv = one_at_a_time(mv)
    is_default = true_cells(mv["default"])
    first = mv[is_default].drop_duplicates("claim").set_index("claim")
    base = first["verdict"]
    alt = mv[~is_default]
    out: dict[str, tuple[str, str]] = {}
    for claim, verdict in base.items():
        moved = alt[(alt["claim"] == claim) & (alt["verdict"] != verdict)]
        parts = {(r.ledger, r.option): f"{r.ledger} {r.option} {ARROW} {r.verdict}"
                 for r in moved.itertuples()}  # fmt: skip
        if "kind" in first.columns and first.loc[claim, "kind"] == SUMMARY_KIND:
            parts = _union(alt[alt["claim"] == claim], base, counted_rows(mv, str(claim)), alt)
        out[str(claim)] = (str(verdict), "; ".join(parts.values()) or ROBUST)
    return out


def _union(own: pd.DataFrame, base: pd.Series, subs: list[str],
           alt: pd.DataFrame) -> dict[tuple[str, str], str]:  # fmt: skip
    """A summary's label parts: per reading (in the multiverse's order) that moves the
    summary or one of its counted rows ``subs``, its verdict and the rows it moves."""
    moved_subs = alt[alt["claim"].isin(subs)]
    moved_subs = moved_subs[
        moved_subs["verdict"].to_numpy() != base[moved_subs["claim"]].to_numpy()
    ]
    summary = str(own["claim"].iloc[0]) if len(own) else ""
    parts: dict[tuple[str, str], str] = {}
    for r in own.itertuples():
        via = moved_subs[(moved_subs["ledger"] == r.ledger) & (moved_subs["option"] == r.option)]
        if r.verdict == base[summary] and via.empty:
            continue
        text = f"{r.ledger} {r.option} {ARROW} {r.verdict}"
        if not via.empty:
            text += VIA + ", ".join(f"{v.claim} {v.verdict}" for v in via.itertuples()) + ")"
        parts[(r.ledger, r.option)] = text
    return parts


def apply_labels(table: pd.DataFrame, mv: pd.DataFrame | None) -> pd.DataFrame:
    """``table`` (claims.csv's rows) with its ``robust`` column from the multiverse ``mv``."""
    out = table.copy()
    if mv is None or mv.empty:
        out["robust"] = NOT_RUN
        return out
    lab = labels(mv)
    col = []
    for claim, verdict in zip(out["claim"], out["verdict"], strict=True):
        if claim not in lab:
            col.append("unknown: not a row of the multiverse (make multiverse)")
            continue
        mv_verdict, text = lab[claim]
        if mv_verdict != verdict:
            col.append(
                f"unknown: the multiverse's default reading gives {mv_verdict} (make multiverse)"
            )
        else:
            col.append(text)
    out["robust"] = col
    return out


def read_multiverse(results_dir: Path) -> pd.DataFrame | None:
    """``results_dir/multiverse.csv``, or None."""
    path = Path(results_dir) / "multiverse.csv"
    return pd.read_csv(path) if path.exists() else None


def flips_of(label: str) -> list[tuple[str, str]]:
    """The ``(reading, verdict)`` pairs of a label (none for ``robust`` or ``unknown``)."""
    if label == ROBUST or label.startswith("unknown"):
        return []
    pairs = []
    for part in label.split("; "):
        reading, _, verdict = part.partition(f" {ARROW} ")
        pairs.append((reading, verdict.split(VIA, 1)[0]))
    return pairs


def flips(df: pd.DataFrame) -> pd.DataFrame:
    """The (option, claim row) pairs whose verdict differs from the default reading's.

    Returns the columns ``ledger, option, claim, default_verdict, verdict, n, n_pass``,
    in the CSV's order; the joint readings are left out (:func:`one_at_a_time`).
    """
    df = one_at_a_time(df)
    base = df[df["default"].astype(bool)].set_index("claim")["verdict"]
    alt = df[~df["default"].astype(bool)].copy()
    alt["default_verdict"] = alt["claim"].map(base)
    out = alt[alt["verdict"] != alt["default_verdict"]]
    return out[["ledger", "option", "claim", "default_verdict", "verdict", "n", "n_pass"]]


def flips_by_claim(df: pd.DataFrame) -> dict[str, list[str]]:
    """For each claims-table row (in the CSV's order), the readings that flip its verdict."""
    f = flips(df)
    claims = list(dict.fromkeys(df["claim"]))
    return {c: [f"{r.ledger} {r.option}" for r in f[f["claim"] == c].itertuples()] for c in claims}
