"""REPORT.md's section on the claims under every reading (``make multiverse``).

Written from ``results/multiverse.csv`` alone (:mod:`experiments.studies.multiverse`
writes it); which readings move which verdicts is
:func:`experiments.claims.robust.flips`, the same function that labels ``claims.csv``.
The text is ``templates/multiverse.md.j2``.
"""

from __future__ import annotations

from pathlib import Path

from ..claims.robust import JOINT, flips, one_at_a_time
from ..claims.table import HEADLINE
from ..claims.verdict import true_cells
from .format import link, render
from .inputs import read_input

TITLE = "## The claims under every reading (multiverse)"


def multiverse_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """The section from ``results_dir/multiverse.csv``; empty if the multiverse has not
    been run. Figure links are relative to ``report_dir``."""
    everything = read_input(Path(results_dir) / "multiverse.csv")
    if everything is None:
        return ""
    df = one_at_a_time(everything)  # the joint primary readings are the headline's
    n_joint = everything.loc[everything["ledger"] == JOINT, "option"].nunique()
    grid = link(Path(figures_dir) / "multiverse.png", report_dir)
    curve = link(Path(figures_dir) / "multiverse_spec_curve.png", report_dir)
    alt = df[~true_cells(df["default"])]
    readings = alt[["ledger", "option"]].drop_duplicates()
    analysis = readings[readings["ledger"].astype(str).str.startswith("X")]
    ledger = readings[~readings["ledger"].astype(str).str.startswith("X")]
    seeds_default = int(df.loc[df["default"].astype(bool), "seeds"].iloc[0])
    seeds_alt = sorted({int(s) for s in alt["seeds"]})
    seed_text = (
        f"{seeds_default} noise seeds per stochastic run in every reading, the claims' own"
        if seeds_alt == [seeds_default]
        else f"the default reading is `claims.csv`'s ({seeds_default} seeds), the other "
        f"readings had {', '.join(map(str, seeds_alt))} seeds per stochastic run"
    )
    base = df[df["default"].astype(bool)].set_index("claim")["verdict"]
    f = flips(df)
    rows = []
    for claim in dict.fromkeys(df["claim"]):
        moved = f[f["claim"] == claim]
        rows.append(
            (
                claim,
                base[claim],
                [f"{r.ledger} {r.option} → {r.verdict}" for r in moved.itertuples()],
            )
        )
    h = df[df["claim"].isin(list(HEADLINE))]
    headline = (
        [f"{v:.3g}" for v in (h["median"].astype(float).min(), h["median"].astype(float).max())]
        if len(h)
        else []
    )
    return render(
        "multiverse.md.j2",
        title=TITLE,
        n_ledger=len(ledger),
        n_items=ledger["ledger"].nunique(),
        n_analysis=len(analysis),
        seed_text=seed_text,
        n_joint=n_joint,
        grid=grid,
        curve=curve,
        rows=rows,
        by_choice=[
            f"{led}: {len(f[f['ledger'] == led])} verdicts move"
            for led in sorted(analysis["ledger"].unique())
        ],
        headline=headline,
    )
