"""Every reading graded by its text: the primary-reading rule (method §12.1) on hand-made
entries, the graded ledger against the multiverse's options, ``results/ledger.csv``, the
headline verdict (``depends``) and the summary's robustness label (union of its rows)."""

from __future__ import annotations

import pandas as pd
import pytest

from experiments.app.io import RESULTS
from experiments.claims.analysis import ANALYSIS_SWITCHES
from experiments.claims.headline import (
    DEPENDS,
    HEADLINES,
    apply_headlines,
    headlines,
    one_at_a_time_headlines,
)
from experiments.claims.robust import ROBUST, counted_rows, flips_of, labels
from experiments.paper.grades import (
    CONTRARY,
    CONVENTION,
    DEFAULT_VALUE,
    FIGURE,
    IMPLIED,
    READINGS,
    SILENT,
    STATED,
    Reading,
    primary,
)
from experiments.paper.ledger import LEDGER
from experiments.report.ledger import grades_table
from experiments.studies.ledger_csv import (
    LEDGER_COLUMNS,
    ledger_frame,
    primary_on,
)
from experiments.studies.readings import SWITCHES
from tests.helpers import multiverse_rows

D = DEFAULT_VALUE


def r(value: str, support: str, specific: bool = False) -> Reading:
    return Reading(value, '§0: "words"' if support != CONVENTION else SILENT, support, specific)


# ------------------------------------------------------------------ the rule


@pytest.mark.parametrize(
    ("readings", "want"),
    [
        ((r(D, CONVENTION), r("a", IMPLIED)), ("a",)),  # implied beats convention (A4)
        ((r(D, STATED), r("a", IMPLIED)), (D,)),  # stated beats implied
        ((r(D, IMPLIED), r("a", FIGURE)), (D,)),  # implied beats figure
        ((r(D, FIGURE), r("a", CONVENTION)), (D,)),  # figure beats convention
        ((r(D, STATED), r("a", STATED)), (D, "a")),  # a tie: both primary (A1)
        ((r(D, STATED), r("a", STATED, True)), ("a",)),  # specific breaks the tie (A16)
        ((r(D, STATED, True), r("a", STATED, True)), (D, "a")),  # both specific: a tie
        ((r(D, IMPLIED), r("a", STATED, True), r("b", STATED)), ("a",)),
        ((r(D, CONVENTION), r("a", CONVENTION)), (D,)),  # text silent: the default alone
        ((r(D, CONTRARY), r("a", CONVENTION), r("b", CONVENTION)), ("a", "b")),
        ((r(D, CONTRARY), r("a", CONVENTION)), ("a",)),  # contrary never primary
        ((r(D, STATED), r("a", CONTRARY)), (D,)),
        ((r(D, CONVENTION), r("a", CONTRARY, True)), (D,)),  # not even when specific
        ((r(D, IMPLIED, False), r("a", CONVENTION, True)), (D,)),  # specific only breaks ties
    ],
)
def test_primary_rule_on_hand_made_entries(readings, want):
    assert primary(readings) == want


def test_primary_refuses_all_contrary_and_repeats():
    with pytest.raises(ValueError, match="contrary"):
        primary((r(D, CONTRARY), r("a", CONTRARY)))
    with pytest.raises(ValueError, match="repeats"):
        primary((r(D, STATED), r(D, IMPLIED)))


def test_reading_refuses_an_unknown_grade_and_an_empty_quote():
    with pytest.raises(ValueError, match="support"):
        Reading(D, "x", "likely")
    with pytest.raises(ValueError, match="quote"):
        Reading(D, "  ", STATED)


# ------------------------------------------------------------------ the graded ledger


def test_every_entry_and_every_multiverse_option_is_graded():
    """Every entry and multiverse option has a graded reading, and every graded value is
    run by the multiverse."""
    graded = {(e, r.value) for e, values in READINGS.items() for r in values}
    run = {(s.ledger, s.option) for s in (*SWITCHES, *ANALYSIS_SWITCHES)}
    ids = [a.id for a in LEDGER] + sorted({s.ledger for s in ANALYSIS_SWITCHES})
    assert [i for i in ids if i not in READINGS] == []
    assert [i for i in READINGS if (i, D) not in graded] == []
    assert sorted(run - graded) == []
    assert [(e, v) for e, v in sorted(graded - run) if v != D] == []


def test_the_ledger_applies_the_rule_as_method_12_1_decides():
    """The decisions method §12.1 states: A1 a tie of two stated values, A4's literal
    x = 0 beyond Nu over the convention `held`, A19 NLGPC's identified start contrary,
    A10's small starts primary on the CSTR only."""
    frame = ledger_frame()
    row = frame.set_index(["id", "value"])
    assert set(primary(READINGS["A1"])) == {D, "noise_var=1e-4"}
    assert primary(READINGS["A4"]) == ("future_x=zero",)
    assert row.loc[("A4", D), "support"] == CONVENTION
    assert row.loc[("A19", "start=identified"), "support"] == CONTRARY
    assert not row.loc[("A19", "start=identified"), "primary"]
    assert row.loc[("A10", "theta0_b=0.001"), "primary_on"] == "the CSTR"
    assert row.loc[("A10", D), "primary_on"] == "models 1–4"
    assert "paper" in READINGS["A1"][1].quote or "10-4" in READINGS["A1"][1].quote


def test_quotes_are_the_papers_words():
    """Every quoted fragment (between double quotes) of a graded value occurs in the
    paper's text (whitespace normalised), where the paper's text is at hand."""
    from pathlib import Path

    paper = Path(__file__).resolve().parents[3] / "shared" / "paper" / "katende-jutan-1996.txt"
    if not paper.exists():
        pytest.skip("the paper's text is not beside the repository")
    import re

    text = " ".join(paper.read_text().split())
    for entry, values in READINGS.items():
        for v in values:
            for q in re.findall(r'"([^"]+)"', v.quote):
                q = " ".join(q.split())
                assert q in text, (entry, v.value, q)


def test_primary_on_competes_only_where_a_value_reaches():
    on = primary_on("A10", READINGS["A10"])
    assert on["theta0_b=-0.001"] == ["the CSTR"]
    assert on["b_sign=positive"] == []


def test_ledger_frame_columns_and_one_row_per_value():
    frame = ledger_frame()
    assert tuple(frame.columns) == LEDGER_COLUMNS
    assert not frame.duplicated(["id", "value"]).any()
    assert set(frame["support"]) <= {STATED, IMPLIED, FIGURE, CONVENTION, CONTRARY}
    assert (frame.groupby("id")["primary"].sum() >= 1).all()
    assert not frame.loc[frame["support"] == CONTRARY, "primary"].any()
    assert "**future_x=zero** (primary)" in grades_table(frame)


def test_committed_ledger_csv_is_the_ledger():
    committed = pd.read_csv(RESULTS / "ledger.csv", keep_default_na=False)
    frame = ledger_frame()
    assert list(committed.columns) == list(frame.columns)
    assert committed[["id", "value", "support"]].values.tolist() == (
        frame[["id", "value", "support"]].values.tolist()
    )
    assert committed["primary"].astype(str).tolist() == frame["primary"].astype(str).tolist()


# ------------------------------------------------------------------ the headline


def _mv(rows: list[tuple[str, str, str, str, bool]]) -> pd.DataFrame:
    """A multiverse table from ``(ledger, option, claim, verdict, applied)``."""
    return multiverse_rows(rows)


GRADED = {
    "A1": (r(D, STATED), r("noise_var=1e-4", STATED)),
    "A4": (r(D, CONVENTION), r("future_x=zero", IMPLIED, True)),
    "A8": (r(D, CONVENTION), r("dead_zone=0", CONTRARY)),
}


def test_a_tie_that_splits_the_verdict_depends_and_names_both():
    mv = _mv(
        [
            (D, D, "C2e", "not reproduced", False),
            ("A1", "noise_var=1e-4", "C2e", "reproduced", True),
            ("A4", "future_x=zero", "C2e", "not reproduced", False),
            ("A8", "dead_zone=0", "C2e", "reproduced", True),
        ]
    )
    h, reason = headlines(mv, GRADED)["C2e"]
    assert h == DEPENDS
    assert "not reproduced under A1 default" in reason
    assert "reproduced under A1 noise_var=1e-4" in reason
    assert "dead_zone" not in reason  # a contrary value is never a headline


def test_the_headline_follows_a_sole_primary_that_is_not_the_default():
    mv = _mv(
        [
            (D, D, "C4a", "reproduced", False),
            ("A1", "noise_var=1e-4", "C4a", "reproduced", True),
            ("A4", "future_x=zero", "C4a", "not reproduced", True),
        ]
    )
    h, reason = one_at_a_time_headlines(mv, GRADED)["C4a"]  # no joint rows: the fallback
    assert h == DEPENDS  # A1's tie gives reproduced, A4's literal reading not reproduced
    assert "not reproduced under A4 future_x=zero" in reason
    assert "joint reading is not run" in reason
    only_a4 = {"A4": GRADED["A4"]}
    assert one_at_a_time_headlines(mv, only_a4)["C4a"] == (
        "not reproduced",
        "the primary readings agree: not reproduced under A4 future_x=zero.",
    )


def test_a_convention_default_stands_where_no_value_has_text_and_a_tie_that_agrees_is_silent():
    mv = _mv(
        [
            (D, D, "C1a", "partly", False),
            ("A1", "noise_var=1e-4", "C1a", "partly", True),
            ("A4", "future_x=zero", "C1a", "reproduced", False),  # not reached: not a candidate
            ("A8", "dead_zone=0", "C1a", "not reproduced", True),
        ]
    )
    assert one_at_a_time_headlines(mv, GRADED)["C1a"] == ("partly", "")


def test_apply_headlines_adds_legal_columns_and_refuses_none():
    mv = _mv([(D, D, "C1a", "partly", False), ("A1", "noise_var=1e-4", "C1a", "reproduced", True)])
    table = pd.DataFrame({"claim": ["C1a"], "verdict": ["partly"]})
    out = apply_headlines(table, mv)
    assert out["headline"].tolist() == [DEPENDS]
    assert set(out["headline"]) <= set(HEADLINES)
    none = apply_headlines(table, None)
    assert none["headline"].tolist() == ["partly"]
    assert "make multiverse" in none["headline_reason"].iloc[0]


# ------------------------------------------------------------------ the summary label


def test_a_summary_label_is_the_union_of_its_counted_rows_flips():
    rows = [
        (D, D, "C1", "partly"),
        (D, D, "C1a", "partly"),
        (D, D, "C1b", "reproduced"),
        (D, D, "C1c", "reproduced"),
        ("A2", "period=100", "C1", "partly"),
        ("A2", "period=100", "C1a", "not reproduced"),
        ("A2", "period=100", "C1b", "reproduced"),
        ("A2", "period=100", "C1c", "not reproduced"),  # not counted: not in the union
        ("A3", "A", "C1", "reproduced"),
        ("A3", "A", "C1a", "reproduced"),
        ("A3", "A", "C1b", "reproduced"),
        ("A3", "A", "C1c", "reproduced"),
    ]
    mv = pd.DataFrame(
        [
            {
                "ledger": a,
                "option": o,
                "claim": c,
                "verdict": v,
                "kind": "summary" if c == "C1" else "claim",
                "counted": c in ("C1a", "C1b"),
                "default": a == D,
            }
            for a, o, c, v in rows
        ]
    )
    assert counted_rows(mv, "C1") == ["C1a", "C1b"]
    lab = labels(mv)
    assert lab["C1"] == (
        "partly",
        "A2 period=100 → partly (via C1a not reproduced); A3 A → reproduced (via C1a reproduced)",
    )
    assert flips_of(lab["C1"][1]) == [("A2 period=100", "partly"), ("A3 A", "reproduced")]
    assert lab["C1b"] == ("reproduced", ROBUST)
    assert lab["C1c"][1] == "A2 period=100 → not reproduced"


# ------------------------------------------------------------------ the report's pieces


def test_reversals_find_a_median_ratio_that_crosses_one_headline_rows_first():
    from experiments.report.findings import ratio_orientation, reversals

    assert ratio_orientation("post-start-up IAE ratio NLGPC/GPC (paired by seed)") == "NLGPC"
    assert ratio_orientation("post-start-up IAE ratio GPC(λ = 1) / NLGPC (paired)") == "GPC"
    assert ratio_orientation("mean |Δu| per sample, ratio NLGPC/GPC") is None
    claims = pd.DataFrame(
        {
            "claim": ["C1a", "C2d"],
            "metric": ["post-start-up IAE ratio NLGPC/GPC", "post-start-up IAE ratio GPC / NLGPC"],
        }
    )
    mv = pd.DataFrame(
        [
            (D, D, "C1a", 200, 23, 1.33, True),
            (D, D, "C2d", 200, 198, 2.08, True),
            ("A3", "A", "C1a", 200, 150, 0.97, False),  # NLGPC now wins C1a
            ("A3", "A", "C2d", 200, 198, 2.0, False),
            ("A2", "period=100", "C1a", 200, 5, 1.5, False),
            ("A2", "period=100", "C2d", 200, 31, 0.656, False),  # GPC wins C2d
        ],
        columns=["ledger", "option", "claim", "n", "n_pass", "median", "default"],
    )
    rev = reversals(claims, mv)
    assert rev[["claim", "ledger", "winner", "default_winner"]].values.tolist() == [
        ["C2d", "A2", "GPC", "NLGPC"],
        ["C1a", "A3", "NLGPC", "GPC"],
    ]


def test_committed_report_states_the_c2d_period_100_reversal_first_and_the_headline():
    """REPORT.md (regenerated from results/) names C2d under A2 period=100 as the first
    reversal with its numbers from multiverse.csv, and the headline column."""
    from experiments.report.findings import reversal_lines
    from experiments.report.verdicts import verdict_section

    lines = [ln for ln in reversal_lines(RESULTS) if ln.startswith("- ")]
    mv = pd.read_csv(RESULTS / "multiverse.csv")
    row = mv[(mv["claim"] == "C2d") & (mv["option"] == "period=100")].iloc[0]
    assert lines[0].startswith("- C2d under A2 period=100: GPC wins")
    assert f"{int(row.n_pass)} of {int(row.n)} runs pass" in lines[0]
    text = verdict_section(RESULTS)
    assert "headline (primary readings)" in text
    claims = pd.read_csv(RESULTS / "claims.csv")
    for c in ("C2", "C3", "C7"):
        h = claims.loc[claims["claim"] == c, "headline"].iloc[0]
        assert f"- {c} {h}:" in text


def test_ledger_section_gives_a4s_literal_verdicts_and_the_non_primary_defaults():
    from experiments.report.ledger import literal_lines, not_primary_defaults

    shown = not_primary_defaults(ledger_frame())
    assert shown[0].startswith("A4 (default `convention`; primary: `future_x=zero`)")
    mv = pd.DataFrame(
        [
            (D, D, "C4", "summary", "reproduced", True),
            ("A4", "future_x=zero", "C4", "summary", "not reproduced", False),
        ],
        columns=["ledger", "option", "claim", "kind", "verdict", "default"],
    )
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        mv.to_csv(Path(d) / "multiverse.csv", index=False)
        (line, _) = literal_lines(Path(d))
    assert "C4 reproduced → not reproduced" in line
    assert "a `convention`" in line


def test_pair_reversals_compare_the_twin_rows_pass_fractions():
    from experiments.report.findings import pair_reversals

    rows = [
        (D, D, "C5-load-model2", 150, 198, True),
        (D, D, "C5-load-model2-gpc", 20, 200, True),
        ("A1", "noise_var=1e-4", "C5-load-model2", 5, 198, False),
        ("A1", "noise_var=1e-4", "C5-load-model2-gpc", 176, 200, False),
        ("A2", "period=25", "C5-load-model2", 100, 198, False),
        ("A2", "period=25", "C5-load-model2-gpc", 50, 200, False),
    ]
    mv = pd.DataFrame(rows, columns=["ledger", "option", "claim", "n_pass", "n", "default"])
    got = pair_reversals(mv)
    assert got[["claim", "ledger", "nlgpc", "gpc", "winner", "default_winner"]].values.tolist() == [
        ["C5-load-model2", "A1", "5/198", "176/200", "GPC", "NLGPC"]
    ]
