"""Section "Verdicts at a glance": one line per claim of ``claims.csv``, the findings and
the claims beyond the paper."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .format import fmt, is_true, markdown_table
from .inputs import read_input


def _counted(df: pd.DataFrame, claim: str) -> pd.DataFrame:
    """The counted sub-claim rows of ``claim``."""
    subs = df[df["claim"].str.startswith(claim) & (df["claim"].str.len() == len(claim) + 1)]
    return subs[subs["counted"].astype(str).str.lower().isin(("true", "1"))]


def passes(r: pd.Series) -> str:
    return f"{int(r['n_pass'])}/{int(r['n'])}"


def verdict_cell(r: pd.Series, df: pd.DataFrame | None = None) -> str:
    """A row's verdict as every table shows it: the verdict, ``borderline`` when its Wilson
    interval holds a cut-off (a summary: which borderline row it rests on)."""
    v = str(r["verdict"])
    if not is_true(r.get("borderline", False)):
        return v
    if r.get("rule") == "counted sub-claims" and df is not None:
        reason = str(r["reason"])
        rests = (
            reason.split("rests on borderline ", 1)[-1].rstrip(".") if "rests on" in reason else ""
        )
        return f"{v} (borderline: rests on {rests})" if rests else f"{v} (borderline)"
    return f"{v} (borderline)"


def robust_cell(r: pd.Series) -> str:
    """A row's robustness label (``claims.csv``'s ``robust``), '' when absent."""
    v = r.get("robust", "")
    return "" if not isinstance(v, str) else v


def we_find(df: pd.DataFrame, claim: str) -> str:
    """The verdict table's short "we find" cell of ``claim``, from claims.csv."""
    from ..claims.verdict import NOT_TESTABLE

    subs = _counted(df, claim)
    if subs.empty:
        return "no counted sub-claim"
    untestable = subs[subs["verdict"] == NOT_TESTABLE]
    testable = subs[subs["verdict"] != NOT_TESTABLE]
    missed = testable[testable["verdict"] != "reproduced"]
    tail = (
        f"; not testable: {', '.join(untestable['claim'])} (no run meets the premise)"
        if len(untestable)
        else ""
    )
    if testable.empty:
        return "no counted sub-claim testable" + tail
    if missed.empty:
        head = (
            "the counted sub-claim reproduced"
            if len(testable) == 1
            else f"all {len(testable)} testable counted sub-claims reproduced"
        )
        return head + tail
    parts = [f"{r['claim']} {verdict_cell(r)} ({passes(r)})" for _, r in missed.iterrows()]
    return (
        f"{len(testable) - len(missed)} of {len(testable)} testable reproduced; "
        + ", ".join(parts)
        + tail
    )


def key_number(df: pd.DataFrame, claim: str) -> str:
    """The testable counted sub-claim with the lowest pass fraction, as ``C2e: 1/20 pass``."""
    subs = _counted(df, claim)
    subs = subs[subs["n"] > 0]
    if subs.empty:
        return ""
    frac = subs["n_pass"] / subs["n"]
    r = subs.loc[frac.idxmin()]
    return f"{r['claim']}: {passes(r)} pass"


def verdict_section(results_dir: Path) -> str:
    """The one-screen verdict table (one line per claim), then the findings' lines."""
    from ..claims.table import BEYOND, CLAIMS_TABLE
    from ..claims.verdict import NOT_TESTABLE, PASS_REPRODUCED

    df = read_input(Path(results_dir) / "claims.csv")
    parts = ["## Verdicts at a glance", ""]
    if df is None or "counted" not in df.columns:
        return "\n".join([*parts, "Claims not evaluated (run `make figures`).", ""])
    rows = []
    for c in CLAIMS_TABLE:
        top = df[df["claim"] == c.id]
        if top.empty:
            continue
        rows.append(
            {
                "claim": c.id,
                "paper says": c.short,
                "we find": we_find(df, c.id),
                "verdict": verdict_cell(top.iloc[0], df),
                "robustness (multiverse)": robust_cell(top.iloc[0]),
                "key number": key_number(df, c.id),
            }
        )
    findings = df[df["kind"] == "finding"]
    untestable = df[(df["verdict"] == NOT_TESTABLE) & (df["rule"] != "counted sub-claims")]
    border = df[df["borderline"].map(is_true)] if "borderline" in df.columns else df.iloc[:0]
    parts += [
        f"The paper's claims (verdict rule in the README: a sub-claim is reproduced when at "
        f"least {PASS_REPRODUCED:.0%} of its runs pass, a claim when all its testable counted "
        "sub-claims are; a row with no run that meets its premise is not testable). The "
        "robustness column is the multiverse's (`results/multiverse.csv`, the section "
        "below): `robust`, or every reading of the paper or of the analysis that changes "
        "the verdict and what it gives.",
        "",
        markdown_table(pd.DataFrame(rows)),
        "",
        f"{len(untestable)} rows of `claims.csv` are not testable "
        f"({', '.join(untestable['claim']) or 'none'}); {len(border)} are borderline, their "
        "Wilson interval holding a cut-off "
        f"({', '.join(border['claim']) or 'none'}).",
        "",
    ]
    parts += _headline_readings(df)
    if not findings.empty:
        frows = [
            {
                "id": r["claim"],
                "finding": r["statement"],
                "we find": r["verdict"],
                "robustness": robust_cell(r),
                "numbers": f"{passes(r)}, threshold {fmt(r['threshold_value'])}",
            }
            for _, r in findings.iterrows()
        ]
        parts += [
            "Findings of this replication (not claims of the paper; not counted; the sign "
            "test is applied to both controllers' offsets):",
            "",
            markdown_table(pd.DataFrame(frows)),
            "",
        ]
    beyond = df[df["statement"].astype(str).str.startswith(BEYOND)]
    if not beyond.empty:
        brows = [
            {
                "id": r["claim"],
                "tests": r["statement"].removeprefix(BEYOND).strip(),
                "verdict": verdict_cell(r),
                "robustness": robust_cell(r),
                "numbers": f"{passes(r)} pass, median {fmt(r['median'])}, threshold "
                f"{r['threshold']}",
            }
            for _, r in beyond.iterrows()
        ]
        parts += [
            "The claims beyond what the paper tested (the GPC tuning map's best tuning, "
            "disturbances for both controllers; not counted, same verdict rule):",
            "",
            markdown_table(pd.DataFrame(brows)),
            "",
        ]
    return "\n".join(parts)


def _headline_readings(df: pd.DataFrame) -> list[str]:
    """One line per reading that changes a claim's summary verdict (from the labels of the
    ``summary`` rows)."""
    from ..claims.robust import flips_of

    by_reading: dict[str, list[str]] = {}
    for _, r in df[df["kind"] == "summary"].iterrows():
        for reading, verdict in flips_of(robust_cell(r)):
            by_reading.setdefault(reading, []).append(f"{r['claim']} → {verdict}")
    if not by_reading:
        return []
    lines = ["Readings that change a claim's verdict:", ""]
    lines += [f"- {reading}: {', '.join(v)}" for reading, v in by_reading.items()]
    return [*lines, ""]
