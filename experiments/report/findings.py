"""Section on NLGPC's weight on x: ``sweeps/nlgpc_lambda_bias.csv``, measured against predicted."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ..claims.robust import one_at_a_time
from ..claims.verdict import true_cells
from .format import fmt, render
from .inputs import read_input


def findings_section(results_dir: Path) -> str:
    """NLGPC's steady-state error against λ, measured and predicted (sweeps/nlgpc_lambda_bias)."""
    df = read_input(Path(results_dir) / "sweeps" / "nlgpc_lambda_bias.csv")
    if df is None:
        return ""
    cols = [c for c in ("lam", "offset_post", "predicted_bias", "iae") if c in df.columns]
    rel = (df["offset_post"] - df["predicted_bias"]).abs() / df["predicted_bias"].abs()
    return render("findings.md.j2", df=df, columns=cols, worst=100 * float(rel.max()))


# --- Reversals: a reading under which the other controller wins ---------------------------

HEADLINE_FIRST = ("C2d", "C3d")  # the headline comparison's rows are stated first


def ratio_orientation(metric: str) -> str | None:
    """Which controller a ratio below 1 favours for a claims row's ``metric``: ``"NLGPC"``
    for ``… ratio NLGPC/GPC``, ``"GPC"`` for ``… ratio GPC(…)/NLGPC``; None for a row that
    is not an IAE ratio of the two controllers."""
    if "IAE ratio" not in metric:
        return None
    head = metric.split("IAE ratio", 1)[1].strip()
    if head.startswith("NLGPC/GPC"):
        return "NLGPC"
    if head.startswith("GPC") and "/NLGPC" in head.replace(" ", ""):
        return "GPC"
    return None


def reversals(claims: pd.DataFrame, mv: pd.DataFrame) -> pd.DataFrame:
    """Every (reading, row) of the multiverse under which the other controller wins an IAE
    comparison: the median ratio on the other side of 1 from the default reading's.

    Columns ``claim, ledger, option, n, n_pass, median, default_median, winner,
    default_winner``; the headline comparison's rows (:data:`HEADLINE_FIRST`) first, then
    the claims table's order, each in the multiverse's order of readings. One reading at
    a time: the joint primary readings are the headline's (:func:`one_at_a_time`).
    """
    mv = one_at_a_time(mv)
    orient = {
        str(r.claim): o
        for r in claims.itertuples()
        if (o := ratio_orientation(str(r.metric))) is not None
    }
    is_default = true_cells(mv["default"])
    base = mv[is_default].drop_duplicates("claim").set_index("claim")["median"].astype(float)
    rows = []
    order = [c for c in HEADLINE_FIRST if c in orient] + [
        c for c in orient if c not in HEADLINE_FIRST
    ]
    alt = mv[~is_default]
    for claim in order:
        low = orient[claim]  # the controller a ratio below 1 favours
        other = "GPC" if low == "NLGPC" else "NLGPC"
        m0 = float(base.get(claim, float("nan")))
        for r in alt[alt["claim"] == claim].itertuples():
            m = float(r.median)
            if not (m == m and m0 == m0) or (m < 1) == (m0 < 1):
                continue
            rows.append(
                {
                    "claim": claim,
                    "ledger": r.ledger,
                    "option": r.option,
                    "n": int(r.n),
                    "n_pass": int(r.n_pass),
                    "median": m,
                    "default_median": m0,
                    "winner": low if m < 1 else other,
                    "default_winner": low if m0 < 1 else other,
                }
            )
    return pd.DataFrame(
        rows,
        columns=[
            "claim",
            "ledger",
            "option",
            "n",
            "n_pass",
            "median",
            "default_median",
            "winner",
            "default_winner",
        ],
    )


GPC_SUFFIX = "-gpc"  # a disturbance row's GPC twin: C5-load-model2 and C5-load-model2-gpc


def _winner(k_nl: int, n_nl: int, k_gpc: int, n_gpc: int) -> str:
    """The controller with the larger pass fraction (``neither`` on a tie or no run)."""
    a = k_nl / n_nl if n_nl else float("nan")
    b = k_gpc / n_gpc if n_gpc else float("nan")
    if not (a == a and b == b) or a == b:
        return "neither"
    return "NLGPC" if a > b else "GPC"


def pair_reversals(mv: pd.DataFrame) -> pd.DataFrame:
    """Every (reading, row pair) under which the other controller passes more often: the
    rows judged for both controllers alike (``X`` for NLGPC and ``X-gpc`` for GPC, the
    disturbance rows), the winner by pass fraction differing from the default's.

    Columns ``claim, ledger, option, nlgpc, gpc, winner, default_winner`` (``nlgpc`` and
    ``gpc`` as ``k/n``), in the multiverse's order; one reading at a time.
    """
    mv = one_at_a_time(mv)
    is_default = true_cells(mv["default"])
    claims = list(dict.fromkeys(mv["claim"].astype(str)))
    pairs = [c for c in claims if f"{c}{GPC_SUFFIX}" in claims]
    cell = mv.set_index(["ledger", "option", "claim"])
    readings = list(dict.fromkeys(zip(mv["ledger"], mv["option"], strict=True)))
    base = mv[is_default].iloc[0]
    rows = []
    for c in pairs:
        d_nl = cell.loc[(base["ledger"], base["option"], c)]
        d_g = cell.loc[(base["ledger"], base["option"], f"{c}{GPC_SUFFIX}")]
        w0 = _winner(int(d_nl["n_pass"]), int(d_nl["n"]), int(d_g["n_pass"]), int(d_g["n"]))
        for led, opt in readings:
            if (led, opt) == (base["ledger"], base["option"]):
                continue
            nl, gp = cell.loc[(led, opt, c)], cell.loc[(led, opt, f"{c}{GPC_SUFFIX}")]
            w = _winner(int(nl["n_pass"]), int(nl["n"]), int(gp["n_pass"]), int(gp["n"]))
            if w != w0 and w != "neither":
                rows.append(
                    {
                        "claim": c,
                        "ledger": led,
                        "option": opt,
                        "nlgpc": f"{int(nl['n_pass'])}/{int(nl['n'])}",
                        "gpc": f"{int(gp['n_pass'])}/{int(gp['n'])}",
                        "winner": w,
                        "default_winner": w0,
                    }
                )
    cols = ["claim", "ledger", "option", "nlgpc", "gpc", "winner", "default_winner"]
    return pd.DataFrame(rows, columns=cols)


def reversal_lines(results_dir: Path) -> list[str]:
    """REPORT.md's list of reversals (from ``claims.csv`` and ``multiverse.csv``), empty
    without both files."""
    claims = read_input(Path(results_dir) / "claims.csv")
    mv = read_input(Path(results_dir) / "multiverse.csv")
    if claims is None or mv is None or "metric" not in claims.columns:
        return []
    rev = reversals(claims, mv)
    top = claims.set_index("claim")
    if rev.empty:
        return [
            "Reversals: no reading of the multiverse makes the other controller win an "
            "IAE comparison (the median ratio stays on its side of 1).",
            "",
        ]
    lines = [
        "Reversals — readings under which the other controller wins an IAE comparison "
        "(the median ratio over the seeds crosses 1; `results/multiverse.csv`):",
        "",
    ]
    for r in rev.itertuples():
        d = top.loc[r.claim]
        lines.append(
            f"- {r.claim} under {r.ledger} {r.option}: {r.winner} wins, median ratio "
            f"{fmt(r.median)} (default {fmt(r.default_median)}, {r.default_winner} wins); "
            f"{r.n_pass} of {r.n} runs pass (default {int(d['n_pass'])} of {int(d['n'])})."
        )
    pairs = pair_reversals(mv)
    if not pairs.empty:
        lines += [
            "",
            "Reversals of the rows judged for both controllers alike (the disturbance "
            "rows: the controller whose runs pass more often changes):",
            "",
        ]
        lines += [
            f"- {r.claim} under {r.ledger} {r.option}: {r.winner} passes more often "
            f"(NLGPC {r.nlgpc}, GPC {r.gpc}; at the default {r.default_winner} does)."
            for r in pairs.itertuples()
        ]
    return [*lines, ""]
