"""Whole-file consistency of the committed multiverse (``results/multiverse.csv``) and of
``claims.csv``'s robustness labels: what ``experiments.checks.results`` checks without a
re-run (see its module doc)."""

from __future__ import annotations

from collections import Counter

import pandas as pd

from ..claims.analysis import ANALYSIS_IDS, ANALYSIS_SWITCHES
from ..claims.headline import apply_headlines
from ..claims.robust import apply_labels
from ..claims.table import CLAIM_IDS, ROW_IDS, row
from ..claims.verdict import DEFAULT_CUTS, SIGN_TEST, SUMMARY, recompute, true_cells
from ..paper.ledger import LEDGER
from ..studies.multiverse import DEFAULT, JOINT, JOINT_READINGS, SWITCHES

MULTIVERSE_COLUMNS = ("ledger", "option", "claim", "kind", "counted", "verdict", "n", "n_pass")
MULTIVERSE_COLUMNS += ("median", "q10", "q90", "default", "applied", "seeds")
_SAME_AS_DEFAULT = ("verdict", "n", "n_pass", "median", "q10", "q90")


def multiverse_problems(df: pd.DataFrame, claims: pd.DataFrame | None = None) -> list[str]:
    """Whatever is inconsistent in a multiverse table (empty: consistent); see the module doc.

    ``claims``: the committed ``claims.csv``, whose verdicts and labels the file must give.
    """
    missing = [c for c in MULTIVERSE_COLUMNS if c not in df.columns]
    if missing:
        return [f"columns missing: {', '.join(missing)}"]
    out: list[str] = []
    for (led, opt), g in df.groupby(["ledger", "option"], sort=False):
        seeds = g["seeds"].unique()
        if len(seeds) != 1 or not float(seeds[0]).is_integer() or int(seeds[0]) < 1:
            out.append(f"{led} {opt}: one positive seed count expected, got {sorted(seeds)[:5]}")
    others = df.loc[df["ledger"] != DEFAULT, "seeds"].unique()
    if len(others) > 1:
        out.append(f"seeds: the readings other than the default differ: {sorted(others)}")
    cuts = {(s.ledger, s.option): s.analysis.cuts for s in ANALYSIS_SWITCHES}
    expected = [(DEFAULT, DEFAULT)] + [(s.ledger, s.option) for s in SWITCHES]
    expected += [(s.ledger, s.option) for s in ANALYSIS_SWITCHES]
    # the joint primary readings (method §12.1, the headline): all of them or none (an older
    # multiverse, the headline then says "joint reading not run"); never a stale one
    if (df["ledger"] == JOINT).any():
        expected += [(j.ledger, j.option) for j in JOINT_READINGS]
    present = set(zip(df["ledger"], df["option"], strict=True))
    out += [f"reading {a} {b}: missing" for a, b in expected if (a, b) not in present]
    out += [
        f"reading {a} {b}: not a reading of experiments.studies.multiverse.SWITCHES"
        for a, b in sorted(present - set(expected))
    ]
    switched = {s.ledger for s in SWITCHES} | {s.ledger for s in ANALYSIS_SWITCHES}
    ids = {a.id for a in LEDGER} | set(ANALYSIS_IDS)
    out += [f"ledger {a.id}: no reading of it" for a in LEDGER if a.id in switched - set(df.ledger)]
    out += [
        f"ledger {x}: switched but not in experiments.paper.ledger" for x in sorted(switched - ids)
    ]
    is_default = (df["ledger"] == DEFAULT) & (df["option"] == DEFAULT)
    for r in df[true_cells(df["default"]) != is_default].itertuples():
        out.append(
            f"{r.ledger} {r.option} {r.claim}: default = {r.default}, should be {not r.default}"
        )
    for r in df[is_default & true_cells(df["applied"])].itertuples():
        out.append(f"{r.ledger} {r.option} {r.claim}: applied = True on the default reading")
    table_ids = list(CLAIM_IDS) + list(ROW_IDS)
    spec = {c: (SUMMARY, "summary", False) for c in CLAIM_IDS}
    spec.update({r: (row(r).rule, row(r).kind, row(r).counted) for r in ROW_IDS})
    base = df[is_default].drop_duplicates("claim").set_index("claim")
    for (led, opt), g in df.groupby(["ledger", "option"], sort=False):
        where = f"{led} {opt}"
        count = Counter(g["claim"])
        gone = [c for c in table_ids if count[c] == 0]
        if gone:
            out.append(f"{where}: claims-table rows missing: {', '.join(gone)}")
        out += [f"{where} {c}: {k} rows, one expected" for c, k in count.items() if k > 1]
        out += [f"{where} {c}: not a row of the claims table" for c in count if c not in spec]
        g = g[g["claim"].isin(list(spec))]
        for r in g.itertuples():
            _, kind, counted = spec[r.claim]
            if r.kind != kind or bool(r.counted) != counted:
                out.append(
                    f"{where} {r.claim}: kind, counted = {r.kind}, {r.counted}; the claims "
                    f"table has {kind}, {counted}"
                )
        c = cuts.get((led, opt), DEFAULT_CUTS)
        records = [
            {
                "claim": r.claim,
                "rule": spec[r.claim][0],
                "n": r.n,
                "n_pass": r.n_pass,
                "threshold_value": c.sign_p if spec[r.claim][0] == SIGN_TEST else float("nan"),
                "counted": spec[r.claim][2],
                "verdict": r.verdict,
            }
            for r in g.itertuples()
        ]
        try:
            verdicts = recompute(records, c)
        except ValueError as e:
            out.append(f"{where}: {e}")
            continue
        for rec, v in zip(records, verdicts, strict=True):
            if rec["verdict"] != v:
                out.append(
                    f"{where} {rec['claim']}: verdict {rec['verdict']!r}, but n = {rec['n']}, "
                    f"n_pass = {rec['n_pass']} give {v!r} ({rec['rule']})"
                )
        for r in g[~true_cells(g["applied"]) & ~true_cells(g["default"])].itertuples():
            if r.claim not in base.index:
                continue
            moved = [c for c in _SAME_AS_DEFAULT if not _equal(getattr(r, c), base.at[r.claim, c])]
            if moved:
                out.append(
                    f"{where} {r.claim}: not applied, yet {', '.join(moved)} differ from the "
                    "default reading's"
                )
    if claims is not None:
        out += _claims_agree(df[is_default], claims)
        if "robust" in claims.columns:
            out += _label_problems("robust", apply_labels(claims, df), claims)
            if "headline" in claims.columns:  # (apply_headlines, experiments.claims.headline)
                out += _label_problems("headline", apply_headlines(claims, df), claims)
    return out


def _claims_agree(default: pd.DataFrame, claims: pd.DataFrame) -> list[str]:
    """The multiverse's default reading against ``claims.csv``: the same verdict, ``n`` and
    ``n_pass`` per row."""
    out = []
    c = claims.set_index("claim")
    for r in default.itertuples():
        if r.claim not in c.index:
            out.append(f"default {r.claim}: not a row of claims.csv")
            continue
        want = c.loc[r.claim]
        for col in ("verdict", "n", "n_pass"):
            if str(want[col]) != str(getattr(r, col)):
                out.append(
                    f"default {r.claim}: {col} {getattr(r, col)!r}, claims.csv has "
                    f"{want[col]!r} (run make multiverse)"
                )
    return out


def _label_problems(col: str, want: pd.DataFrame, claims: pd.DataFrame) -> list[str]:
    """``claims.csv``'s column ``col`` against ``want``'s (the labels the multiverse gives)."""
    wanted = want.set_index("claim")[col]
    got = claims.set_index("claim")[col]
    got = got.fillna("") if col == "robust" else got
    return [
        f"claims.csv {c}: {col} = {got[c]!r}, the multiverse gives {wanted[c]!r}"
        for c in got.index
        if got[c] != wanted[c]
    ]


def _equal(a: object, b: object) -> bool:
    return bool(a == b) or (pd.isna(a) and pd.isna(b))  # type: ignore[arg-type]
