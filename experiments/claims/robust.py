"""Each claims row's robustness label, computed from the multiverse (``results/multiverse.csv``).

The label (``claims.csv``'s ``robust`` column) is ``robust`` when no reading of the
multiverse — a ledger switch (A1 …) or an analysis choice (X1 …, method §11.1) —
changes the row's verdict, and otherwise lists every reading that does and the
verdict it gives, in the multiverse's order::

    A14 root_rule=nearest → reproduced; X4 floor=zero → partly

A row the multiverse has not judged, or whose default verdict there differs from
the table's own (the multiverse is older than the table), is labelled
``unknown: …`` with the reason; ``make multiverse`` writes the labels afresh
(``make multiverse`` relabels ``claims.csv`` after the study runs:
:func:`experiments.claims.assemble.relabel`).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

ROBUST = "robust"
ARROW = "→"
NOT_RUN = "unknown: the multiverse has not been run (make multiverse)"


def _true(col: pd.Series) -> pd.Series:
    return col.astype(str).str.strip().str.lower().isin(("true", "1", "1.0"))


def labels(mv: pd.DataFrame) -> dict[str, tuple[str, str]]:
    """Per claims row of the multiverse table: ``(default verdict, label)``."""
    is_default = _true(mv["default"])
    base = mv[is_default].drop_duplicates("claim").set_index("claim")["verdict"]
    alt = mv[~is_default]
    out: dict[str, tuple[str, str]] = {}
    for claim, verdict in base.items():
        moved = alt[(alt["claim"] == claim) & (alt["verdict"] != verdict)]
        text = "; ".join(f"{r.ledger} {r.option} {ARROW} {r.verdict}" for r in moved.itertuples())
        out[str(claim)] = (str(verdict), text or ROBUST)
    return out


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
        pairs.append((reading, verdict))
    return pairs


def flips(df: pd.DataFrame) -> pd.DataFrame:
    """The (option, claim row) pairs whose verdict differs from the default reading's.

    Returns the columns ``ledger, option, claim, default_verdict, verdict, n, n_pass``,
    in the CSV's order.
    """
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
