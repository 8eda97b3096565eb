"""Section "Ambiguity ledger": :data:`experiments.paper.ledger.LEDGER` as a table, and every
value graded by its text from ``results/ledger.csv`` (:mod:`experiments.studies.ledger_csv`,
``make report``; method §12.1), with what the positive verdicts rest on (A4) from
``results/multiverse.csv``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from ..app.csvfile import read_csv
from ..claims.verdict import is_true, true_cells
from ..paper.grades import DEFAULT_VALUE, READINGS
from ..paper.ledger import LEDGER, Ambiguity, config_value
from .format import markdown_table, render

LEDGER_CSV = "ledger.csv"  # results/<this>
PLANT_GROUPS = ("models 1–4", "the CSTR")  # the groups of ledger.csv's primary_on


def read_ledger(results_dir: Path) -> pd.DataFrame | None:
    """``results_dir/ledger.csv`` (empty cells as ''), or None."""
    path = Path(results_dir) / LEDGER_CSV
    return read_csv(path, keep_default_na=False) if path.exists() else None


def ledger_table(ledger: Sequence[Ambiguity] = LEDGER) -> str:
    """The ambiguity ledger as one markdown table."""
    rows = []
    for a in ledger:
        keys = "<br>".join(
            f"`{s.key}` = `{config_value(s.default)}`"
            + (f" ({', '.join(s.overrides)})" if s.overrides else "")
            for s in a.settings
        )
        rows.append(
            {
                "id": a.id,
                "topic": a.topic,
                "the paper": a.paper,
                "switch = default": keys,
                "default": a.default,
                "options": a.options,
                "why": a.why,
            }
        )
    return markdown_table(pd.DataFrame(rows))


def grades_table(df: pd.DataFrame) -> str:
    """Every value's grade and quote, the primary ones in bold (``results/ledger.csv``)."""
    rows = [
        {
            "id": r.id,
            "value": f"**{r.value}** (primary{_on(r.primary_on)})"
            if is_true(r.primary)
            else r.value,
            "support": r.support + (", specific" if is_true(r.specific) else ""),
            "rests on": r.quote,
        }
        for r in df.itertuples()
    ]
    return markdown_table(pd.DataFrame(rows))


def _on(where: object) -> str:
    """`` on the CSTR`` unless a value is primary on every plant group."""
    w = str(where)
    return "" if not w or all(g in w for g in PLANT_GROUPS) else f" on {w}"


def not_primary_defaults(df: pd.DataFrame) -> list[str]:
    """``A4 (primary: future_x=zero)``: each entry whose default is not primary on some
    plant group, with the value(s) that are (``results/ledger.csv``'s cells)."""
    out = []
    for entry, rows in df.groupby("id", sort=False):
        default = rows[rows["value"] == DEFAULT_VALUE].iloc[0]
        groups = [g for g in PLANT_GROUPS if g not in str(default["primary_on"]).split(" and ")]
        if not groups:
            continue
        on = pd.Series([any(g in str(t) for g in groups) for t in rows["primary_on"]], rows.index)
        prim = rows[on & (rows["value"] != DEFAULT_VALUE) & rows["primary"].map(is_true)]
        shown = ", ".join(f"`{v}`" for v in prim["value"])
        where = "" if len(groups) == len(PLANT_GROUPS) else f" on {' and '.join(groups)}"
        out.append(f"{entry}{where} (default `{default['support']}`; primary: {shown})")
    return out


def literal_lines(results_dir: Path, entry: str = "A4", value: str = "future_x=zero") -> list[str]:
    """What the positive verdicts rest on: every claim's summary verdict at the default and
    under ``entry``'s ``value`` (A4's literal x = 0 beyond Nu), from ``multiverse.csv``."""
    path = Path(results_dir) / "multiverse.csv"
    if not path.exists():
        return []
    mv = read_csv(path)
    is_default = true_cells(mv["default"])
    summ = mv[mv["kind"] == "summary"]
    base = summ[is_default[summ.index]].set_index("claim")["verdict"]
    lit = summ[(summ["ledger"] == entry) & (summ["option"] == value)].set_index("claim")
    if lit.empty:
        return []
    cells = [f"{c} {base[c]} → {lit.loc[c, 'verdict']}" for c in base.index if c in lit.index]
    (reading,) = [r for r in READINGS[entry] if r.value == DEFAULT_VALUE]
    return [
        f"**{entry}: the positive verdicts rest on the default, a `{reading.support}`.** "
        f"Under the reading the text implies ({entry} `{value}`) the claims' verdicts are "
        f"(default → {value}): {'; '.join(cells)} (`results/multiverse.csv`).",
        "",
    ]


def ledger_section(results_dir: Path | None = None) -> str:
    """The ledger table, then (with ``results_dir/ledger.csv``) every value graded and
    (with ``multiverse.csv``) A4's literal-reading verdicts."""
    df = read_ledger(results_dir) if results_dir is not None else None
    return render(
        "ledger.md.j2",
        ledger=ledger_table(),
        grades=None if df is None else grades_table(df),
        not_primary=[] if df is None else not_primary_defaults(df),
        literal=literal_lines(results_dir) if results_dir is not None else [],
    )
