"""Section "Verdicts at a glance": one line per claim of ``claims.csv``, the findings and
the claims beyond the paper."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ..claims.headline import AT, NOT_RUN
from ..claims.robust import flips_of
from ..claims.table import BEYOND, CLAIMS_TABLE
from ..claims.verdict import NOT_TESTABLE, PASS_REPRODUCED, is_true, true_cells
from ..paper.grades import DEFAULT_VALUE, READINGS, primary
from .findings import reversal_lines
from .format import fmt, render
from .inputs import read_input


def _counted(df: pd.DataFrame, claim: str) -> pd.DataFrame:
    """The counted sub-claim rows of ``claim``."""
    subs = df[df["claim"].str.startswith(claim) & (df["claim"].str.len() == len(claim) + 1)]
    return subs[true_cells(subs["counted"])]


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


def headline_cell(r: pd.Series) -> str:
    """A row's headline (``claims.csv``'s ``headline``), its verdict where the column is
    absent (a claims.csv older than the headline)."""
    v = r.get("headline", "")
    return v if isinstance(v, str) and v else str(r["verdict"])


POSITIVE = ("reproduced", "partly")  # the summary verdicts a claim can lose
NOT_REPRODUCED = "not reproduced"


def joint_lines(df: pd.DataFrame, mv: pd.DataFrame | None = None) -> list[str]:
    """What the joint primary reading concludes, from ``claims.csv``'s summary rows (their
    ``verdict`` at the defaults, ``headline`` and ``headline_reason``); with the multiverse
    ``mv``, which of the replaced defaults removes a lost claim by itself (its entry's
    primary value switched alone gives ``not reproduced``)."""
    if "headline_reason" not in df.columns:
        return []
    tops = df[df["kind"] == "summary"]
    why = tops["headline_reason"].map(lambda v: v if isinstance(v, str) else "")
    if tops.empty:
        return []
    if why.str.startswith(NOT_RUN).any():
        return [
            "**The joint primary reading has not been run** (`python -m "
            "experiments.studies.multiverse --readings joint`): the headlines below are "
            "taken one entry at a time, the others at the default, and can mix entries.",
            "",
        ]
    heads = [headline_cell(r) for _, r in tops.iterrows()]
    cells = [f"{c} {v} → {h}" for c, v, h in zip(tops["claim"], tops["verdict"], heads,
             strict=True)]  # fmt: skip
    lost = [c for c, v, h in zip(tops["claim"], tops["verdict"], heads, strict=True)
            if v in POSITIVE and h == NOT_REPRODUCED]  # fmt: skip
    named = list(
        dict.fromkeys(
            part.strip()
            for w, c in zip(why, tops["claim"], strict=True)
            if c in lost and AT in w
            for part in w.split(AT, 1)[1].strip().rstrip(".").split(", ")
        )
    )
    lines = [
        f"**The joint primary reading** (every entry at its primary value at once; default → "
        f"headline): {'; '.join(cells)}."
    ]
    if lost:
        lines[0] += (
            f" {len(lost)} of the {len(tops)} claims are positive at the defaults and not "
            f"reproduced under it ({', '.join(lost)}); their positive verdicts are taken at "
            f"{', '.join(named)}."
        )
        lines[0] += _alone(lost, named, mv)
    return [*lines, ""]


def _alone(lost: list[str], named: list[str], mv: pd.DataFrame | None) -> str:
    """Per replaced default, the lost claims its entry's primary value removes by itself
    (one entry at a time, ``mv``'s rows): there the positive verdict rests on that default."""
    if mv is None:
        return ""
    out = []
    for part in named:
        entry = part.split(" ", 1)[0]
        grade = part.split("(", 1)[-1].rstrip(")") if "(" in part else ""
        (value, *more) = [v for v in primary(READINGS.get(entry, ())) if v != DEFAULT_VALUE] or [""]
        if not value or more:
            continue
        alone = mv[(mv["ledger"] == entry) & (mv["option"] == value)].set_index("claim")["verdict"]
        gone = [c for c in lost if alone.get(c) == NOT_REPRODUCED]
        if gone:
            out.append(
                f" {entry} `{value}` alone (the others at the default) gives not reproduced "
                f"for {', '.join(gone)}: those positive verdicts rest on {entry}'s default, "
                f"a `{grade}`."
            )
    return "".join(out)


def _headline_lines(df: pd.DataFrame) -> list[str]:
    """Why each summary's headline is what it is, where a primary reading differs from the
    project's default (``headline_reason``)."""
    if "headline_reason" not in df.columns:
        return []
    tops = df[
        (df["kind"] == "summary")
        & df["headline_reason"].map(lambda v: isinstance(v, str) and bool(v))
    ]
    if tops.empty:
        return []
    lines = ["Headlines under the primary readings:", ""]
    lines += [
        f"- {r['claim']} {headline_cell(r)}: {r['headline_reason']}" for _, r in tops.iterrows()
    ]
    return [*lines, ""]


def we_find(df: pd.DataFrame, claim: str) -> str:
    """The verdict table's short "we find" cell of ``claim``, from claims.csv."""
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
    df = read_input(Path(results_dir) / "claims.csv")
    if df is None or "counted" not in df.columns:
        return render("verdicts.md.j2", rows=None)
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
                "headline (primary readings)": headline_cell(top.iloc[0]),
                "at the defaults": verdict_cell(top.iloc[0], df),
                "robustness (multiverse)": robust_cell(top.iloc[0]),
                "key number": key_number(df, c.id),
            }
        )
    findings = df[df["kind"] == "finding"]
    untestable = df[(df["verdict"] == NOT_TESTABLE) & (df["rule"] != "counted sub-claims")]
    border = df[df["borderline"].map(is_true)] if "borderline" in df.columns else df.iloc[:0]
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
    beyond = df[df["statement"].astype(str).str.startswith(BEYOND)]
    brows = [
        {
            "id": r["claim"],
            "tests": r["statement"].removeprefix(BEYOND).strip(),
            "verdict": verdict_cell(r),
            "robustness": robust_cell(r),
            "numbers": f"{passes(r)} pass, median {fmt(r['median'])}, threshold {r['threshold']}",
        }
        for _, r in beyond.iterrows()
    ]
    return render(
        "verdicts.md.j2",
        reproduced=f"{PASS_REPRODUCED:.0%}",
        rows=pd.DataFrame(rows),
        lines=[
            *joint_lines(df, read_input(Path(results_dir) / "multiverse.csv")),
            *_headline_lines(df),
            *reversal_lines(Path(results_dir)),
        ],
        untestable=list(untestable["claim"]),
        border=list(border["claim"]),
        readings=_headline_readings(df),
        findings=pd.DataFrame(frows) if frows else None,
        beyond=pd.DataFrame(brows) if brows else None,
    )


def _headline_readings(df: pd.DataFrame) -> list[str]:
    """One line per reading that changes a claim's summary verdict (from the labels of the
    ``summary`` rows)."""
    by_reading: dict[str, list[str]] = {}
    for _, r in df[df["kind"] == "summary"].iterrows():
        for reading, verdict in flips_of(robust_cell(r)):
            if verdict != r["verdict"]:  # a summary's label also names its rows' flips
                by_reading.setdefault(reading, []).append(f"{r['claim']} → {verdict}")
    if not by_reading:
        return []
    lines = ["Readings that change a claim's verdict:", ""]
    lines += [f"- {reading}: {', '.join(v)}" for reading, v in by_reading.items()]
    return [*lines, ""]
