"""The claims table as data (experiments/claims/table.py and each claim's module) and the
rows built from it."""

from __future__ import annotations

import math
import re
import string

import numpy as np
import pytest

from experiments.claims import criteria
from experiments.claims.rows import COLUMNS, Evidence, build_row, quantile, summary_row
from experiments.claims.table import (
    BEYOND,
    CLAIM,
    CLAIM_IDS,
    CLAIMS_TABLE,
    FINDING,
    ROWS,
    SENSITIVITY,
    Row,
    claim_of,
    row,
    rows_of,
)
from experiments.claims.verdict import (
    ALL_RUNS,
    FRACTION,
    NOT_REPRODUCED,
    NOT_TESTABLE,
    PARTLY,
    REPRODUCED,
    RULES,
    SIGN_TEST,
    SUMMARY,
    SYSTEMATIC,
    Cuts,
    recompute,
    wilson_interval,
)


def test_every_row_is_complete_and_unique():
    ids = [r.id for r in ROWS]
    assert len(ids) == len(set(ids))
    for r in ROWS:
        # C2a, C5λ; a row that re-reads one has suffixes: C2e-map, C2e-persists,
        # C2e-map-persists-nf, or is a disturbance row of C5: C5-load-model2, …-gpc
        pattern = rf"{r.claim}[a-zλ](-[a-z]+)*|C5-[a-zA-Z]+(-(up|down))?-[a-z0-9]+(-gpc)?"
        assert r.claim in CLAIM_IDS and re.fullmatch(pattern, r.id), r.id
        assert r.kind in (CLAIM, FINDING)
        assert r.rule in RULES and r.rule != SUMMARY
        assert r.criterion in criteria.CRITERIA or r.criterion in ("cstr", "")
        assert (r.criterion == "") == (r.rule == SIGN_TEST)
        assert r.statement and r.metric and r.threshold and r.source and r.reason and r.runs
        assert r.source.startswith(("formula", "constant", "per seed"))
    for c in CLAIM_IDS:
        assert any(r.counted for r in rows_of(c)), c


def test_findings_and_sensitivity_rows_are_not_counted():
    for r in ROWS:
        if r.kind == FINDING or r.statement.startswith((SENSITIVITY, BEYOND)):
            assert not r.counted, r.id
        if r.kind == FINDING:
            assert r.rule in (SIGN_TEST, ALL_RUNS) and r.quote == ""
        else:
            assert r.rule == FRACTION and r.quote, r.id


def test_templates_name_only_fields():
    """Every placeholder of a template is a plain field name (no attribute or index access)."""
    for r in ROWS:
        for text in (r.statement, r.metric, r.threshold, r.reason, r.untestable):
            for _, name, _, _ in string.Formatter().parse(text):
                if name is not None:
                    assert name.isidentifier(), (r.id, name)


def test_row_lookup():
    assert row("C2e").claim == "C2"
    with pytest.raises(KeyError, match="C9z"):
        row("C9z")
    assert [r.id for r in rows_of("C4")] == ["C4a", "C4b", "C4c"]


def test_each_claim_is_whole_in_its_module_and_the_table_lists_them_in_order():
    """One Claim per claim (C2 and C3 from one module): its rows are the table's rows of
    that claim, in order, and the table is their rows claim after claim."""
    assert CLAIM_IDS == ("C1", "C2", "C3", "C4", "C5", "C6", "C7")
    assert [c.id for c in CLAIMS_TABLE] == list(CLAIM_IDS)
    assert tuple(r for c in CLAIMS_TABLE for r in c.rows) == ROWS
    for c in CLAIMS_TABLE:
        assert c.rows and {r.claim for r in c.rows} == {c.id}
        assert c.statement and c.quote and c.short
        assert claim_of(c.id) is c
    assert claim_of("C3").quote.startswith("It is clear that GPC")
    with pytest.raises(KeyError, match="C9: not a claim"):
        claim_of("C9")


ROW = Row(
    id="X1a",
    claim="X1",
    kind=CLAIM,
    statement="offset small at {where}",
    quote="q",
    runs="r",
    metric="max |offset|",
    criterion="stable and <=",
    threshold="stable and <= {threshold_value:.3g}",
    source="constant",
    rule=FRACTION,
    counted=True,
    reason="{n_pass}/{n} pass, median {median:.3g}, {extra}",
)


def _ev(values, stable=None, limit=0.1):
    stable = [True] * len(values) if stable is None else stable
    return Evidence(values, stable, limit, limit, {"where": "w = 0", "extra": "x"})


def test_build_row_applies_the_criterion_and_the_rule():
    # 18 of 20 at or below the limit: reproduced; the 19th fails by being unstable.
    values = [0.1] * 18 + [0.05, 0.2]
    stable = [True] * 18 + [False, True]
    out = build_row(ROW, _ev(values, stable))
    assert list(out) == COLUMNS
    assert (out["n"], out["n_pass"], out["verdict"]) == (20, 18, REPRODUCED)
    assert out["threshold"] == "stable and <= 0.1" and out["threshold_value"] == 0.1
    assert out["statement"] == "offset small at w = 0"
    # 18/20: the Wilson interval 0.699–0.972 holds 0.9: borderline, said first in the reason
    assert out["borderline"] is True and out["deterministic"] is False
    assert out["reason"] == (
        "Borderline: 18/20 = 0.9, interval 0.699–0.972 holds the cut-off 0.9. "
        "18/20 pass, median 0.1, x"
    )
    assert out["counted"] is True and out["rule"] == FRACTION and out["kind"] == CLAIM
    assert out["median"] == 0.1 and out["q10"] == pytest.approx(0.1) and out["q90"] == 0.1
    # one more failure: 17/20 → partly
    values[0] = 0.1 + 1e-12
    assert build_row(ROW, _ev(values, stable))["verdict"] == PARTLY


def test_build_row_uses_precomputed_passes_and_sign_tests():
    out = build_row(
        ROW,
        Evidence(
            [1.0, 2.0], [True, True], 0.1, 0.1, {"where": "", "extra": ""}, passed=[True, True]
        ),
    )
    assert (out["n_pass"], out["verdict"]) == (2, REPRODUCED)
    sign = Row(
        **{
            **ROW.__dict__,
            "rule": SIGN_TEST,
            "criterion": "",
            "kind": FINDING,
            "reason": "{n_negative} of {n}, p = {p:.2g}",
        }
    )
    out = build_row(sign, Evidence([-0.1] * 19 + [0.1], [True] * 20, facts={"where": ""}))
    assert (out["n"], out["n_pass"], out["verdict"]) == (20, 19, SYSTEMATIC)
    assert out["threshold_value"] == 0.05 and out["reason"] == "19 of 20, p = 4e-05"


def test_summary_row_combines_counted_rows_only_and_recomputes():
    subs = [
        build_row(ROW, _ev([0.0] * 10)),
        build_row(Row(**{**ROW.__dict__, "id": "X1b", "counted": False}), _ev([1.0] * 10)),
        build_row(Row(**{**ROW.__dict__, "id": "X1c"}), _ev([0.0] * 10)),
    ]
    for s in subs:
        s["claim"] = s["claim"].replace("X1", "C4")
    top = summary_row(claim_of("C4"), subs, 20)
    assert list(top) == COLUMNS
    assert top["statement"] == next(c.statement for c in CLAIMS_TABLE if c.id == "C4")
    assert top["verdict"] == REPRODUCED and top["n"] == 20 and top["n_pass"] == 2
    assert top["rule"] == SUMMARY and top["kind"] == "summary" and top["counted"] is False
    assert top["metric"] == "verdicts of the counted sub-claims"
    assert all(math.isnan(top[k]) for k in ("median", "q10", "q90", "threshold_value"))
    assert top["threshold"] == "all of C4a, C4c reproduced"
    # 10/10 of C4a, C4c: intervals 0.72–1 hold 0.9, but moving either to partly moves the
    # summary: it rests on both
    assert top["reason"] == (
        "C4a reproduced, C4b not reproduced, C4c reproduced; counted: C4a, C4c; "
        "n = runs behind the claim. The verdict rests on borderline C4a, C4c."
    )
    assert top["borderline"] is True
    assert subs[1]["verdict"] == NOT_REPRODUCED
    assert recompute([top, *subs]) == [top["verdict"]] + [s["verdict"] for s in subs]
    subs[1]["counted"] = True
    assert summary_row(claim_of("C4"), subs, 20)["verdict"] == PARTLY


def test_quantile_keeps_inf_and_matches_numpy_on_finite_data():
    rng = np.random.default_rng(0)
    x = rng.normal(size=21)
    for q in (0.1, 0.25, 0.5, 0.9):
        assert quantile(x, q) == pytest.approx(np.quantile(x, q))
    assert quantile([1.0, 3.0], 0.25) == pytest.approx(1.5)
    assert quantile([1.0, 2.0, 3.0], 0.75) == pytest.approx(2.5)  # interpolated above lo = 1
    assert quantile([3.0], 0.5) == 3.0
    assert quantile([2.0, math.nan, 1.0], 0.5) == 1.5  # NaN left out
    assert quantile([1.0, 2.0, math.inf], 0.5) == 2.0
    assert quantile([1.0, math.inf], 0.5) == math.inf  # numpy would give nan
    assert quantile([-math.inf, 1.0], 0.5) == -math.inf
    assert quantile([math.inf] * 3, 0.1) == math.inf
    assert quantile([math.inf] * 2, 0.5) == math.inf
    assert math.isnan(quantile([], 0.5))
    assert math.isnan(quantile([math.nan], 0.5))


def test_a_missing_value_is_left_out_of_the_quantiles_and_fails():
    out = build_row(ROW, _ev([0.0, None, 0.05]))
    assert (out["n"], out["n_pass"]) == (3, 2)
    assert out["median"] == pytest.approx(0.025)


def test_a_zero_mean_offset_is_not_negative_in_the_sign_test():
    sign = Row(**{**ROW.__dict__, "rule": SIGN_TEST, "criterion": "", "reason": "{n_negative}"})
    out = build_row(sign, Evidence([0.0, -0.1, 0.1], [True] * 3, facts={"where": ""}))
    assert out["n_pass"] == 1 and out["reason"] == "1"
    out = build_row(sign, Evidence([0.0, -0.1, None], [True] * 3, facts={"where": ""}))
    assert out["n_pass"] == 1


def test_precomputed_passes_are_read_as_truth_values():
    ev = Evidence(
        [1.0, 2.0, 3.0], [True] * 3, 0.1, 0.1, {"where": "", "extra": ""}, passed=[1, 0, 2]
    )
    out = build_row(ROW, ev)
    assert (out["n"], out["n_pass"]) == (3, 2)


def test_evidence_arrays_are_not_modified():
    values = np.array([0.0, 1.0])
    build_row(ROW, _ev(values))
    assert values.tolist() == [0.0, 1.0]


# The comparison each statement calls for ("controls well" = small offset, "worse" = a ratio
# above the band, ...): changing a row's comparison in the table fails here.
EXPECTED_CRITERIA = {
    "C1a": "within a factor",
    "C1b": ">",
    "C1c": "within a factor",
    "C1d": ">",
    "C2a": "stable and <=",
    "C2b": "unstable or >",
    "C2c": "stable and <",
    "C2d": ">",
    "C2e": "stable and >",
    "C2f": "",
    "C4a": "stable and <=",
    "C4b": "",
    "C5λ": "<=",
    "C6a": "cstr",
}


def test_each_row_uses_the_comparison_its_statement_calls_for():
    for rid, name in EXPECTED_CRITERIA.items():
        assert row(rid).criterion == name, rid
        c3 = rid.replace("C2", "C3")
        if c3 != rid:
            assert row(c3).criterion == name, c3
    for letter in "abcde":  # C5: an unstable run fails "no steady-state error" (n = all runs)
        assert row(f"C5{letter}").criterion == "stable and <="
        assert row(f"C7{letter}").criterion == "stable and <="
    for letter in "bcde":
        assert row(f"C6{letter}").criterion == "cstr"


def test_sign_evidence_counts_stable_seeds_only_and_c5_filters_unstable_ones():
    import pandas as pd

    from experiments.claims import evidence as ev
    from experiments.claims.no_steady_state_error import (
        MISMATCH_CASES,
        NLGPC_LAMBDAS,
        c5,
        lambda_key,
        mismatch_key,
    )

    df = pd.DataFrame(
        {
            "unstable": [0, 0, 1, 0],
            "mean_offset_post": [-0.1, -0.2, np.nan, 0.3],
            "x_clips": [3, 0, 0, 5],
            "offset_post": [0.01, 0.02, np.inf, 0.5],
            "tau_offset": [0.1] * 4,
            "iae_post": [1.0, 2.0, np.inf, 3.0],
            "max_abs_u": [1.0] * 4,
            "unstable_at": [-1, -1, 7, -1],
        }
    )
    from experiments.claims.analysis import DEFAULT, Taus

    df = df.assign(tau_w10=0.1, tau_band=0.0, deterministic=False, seed=range(4), status="ok")
    j = ev.Judge(DEFAULT, Taus.of(DEFAULT, None))
    e = ev.sign_evidence(df, j)
    assert list(e.values) == [-0.1, -0.2, 0.3] and e.facts["n_x_clipped"] == 1
    o = ev.offset_evidence(df, j)
    assert list(o.stable) == [True, True, False, True] and o.threshold_value == 0.1
    assert o.facts["unstable_note"] == "1 unstable, at samples [7]"
    frames = {}
    for case in MISMATCH_CASES:
        frames[mismatch_key(case)] = df.assign(seed=range(4))
        frames[mismatch_key(case, noise_free=True)] = df.iloc[:1].assign(seed=0)
    for lam in NLGPC_LAMBDAS:
        frames[lambda_key(lam)] = pd.DataFrame(
            {
                "unstable": [0],
                "offset_post": [lam],
                "lambda_bias_pred": [lam],
                "tau_paper_noise": [0.1],
                "tau_paper_w10": [0.1],
                "tau_band": [0.0],
                "deterministic": [True],
                "max_abs_offset": [lam],
                "iae": [1.0],
            }
        )
    evidence, _ = c5(frames, j, disturbances=False)
    a = build_row(row("C5a"), evidence["C5a"])
    assert (a["n"], a["n_pass"]) == (4, 2)  # the unstable seed fails "no steady-state error"
    assert "1 of 4 unstable; 2 of the 3 stable seeds within it" in a["reason"]
    assert "fails in every run" not in a["reason"]
    # every run unstable: n counts them, the verdict says the claim fails, the reason why
    gone = {
        k: v.assign(unstable=1, offset_post=np.inf) if k.group == "c5" else v
        for k, v in frames.items()
    }
    evidence, _ = c5(gone, j, disturbances=False)
    b = build_row(row("C5b"), evidence["C5b"])
    assert (b["n"], b["n_pass"], b["verdict"]) == (4, 0, "not reproduced")
    assert "4 of 4 unstable: the premise" in b["reason"] and "fails in every run" in b["reason"]
    assert "0 of the 0 stable seeds" in b["reason"]
    lam_row = build_row(row("C5λ"), evidence["C5λ"])
    assert (lam_row["n"], lam_row["n_pass"]) == (5, 4)  # every λ but 1 is <= 0.1 (0.1 at it)
    assert lam_row["verdict"] == "finding: does not hold"


def test_summary_row_names_the_untestable_the_rows_beyond_and_what_it_rests_on():
    """Every note of a summary's reason, and its flags, from hand-made sub-claim rows."""

    def sub(claim, verdict, counted=True, n=200, n_pass=200, edge=False):
        return {"claim": claim, "verdict": verdict, "counted": counted, "rule": FRACTION,
                "n": n, "n_pass": n_pass, "borderline": edge}  # fmt: skip

    subs = [
        sub("C4a", REPRODUCED),
        sub("C4b", NOT_TESTABLE, n=0, n_pass=0),
        sub("C4c", REPRODUCED, n=10, n_pass=10, edge=True),  # partly across 0.9: it decides
        sub("C4-load-model2", NOT_REPRODUCED, counted=False),  # beyond the paper
    ]
    top = summary_row(claim_of("C4"), subs, 410)
    assert top["reason"] == (
        "C4a reproduced, C4b not testable, C4c reproduced (1 rows beyond the paper, not "
        "counted); counted: C4a, C4b, C4c; n = runs behind the claim. 1 of 3 counted "
        "sub-claims not testable (C4b), left out of the verdict. The verdict rests on "
        "borderline C4c."
    )
    assert (top["verdict"], top["n"], top["n_pass"]) == (REPRODUCED, 410, 2)
    assert top["borderline"] is True and top["deterministic"] is False
    plain = summary_row(claim_of("C4"), [sub("C4a", REPRODUCED)], 200)
    assert plain["reason"] == "C4a reproduced; counted: C4a; n = runs behind the claim."
    assert plain["borderline"] is False


def test_a_rows_interval_and_borderline_follow_the_cuts_it_is_given():
    out = build_row(ROW, _ev([0.0] * 20))  # 20 of 20: Wilson 0.839–1 holds 0.9
    assert (out["ci_low"], out["ci_high"]) == wilson_interval(20, 20)
    assert out["ci_low"] < out["ci_high"] and out["borderline"] is True
    assert build_row(ROW, _ev([0.0] * 20), Cuts(0.8, 0.1))["borderline"] is False
    at_the_end = build_row(ROW, _ev([0.0] * 20), Cuts(1.0, 0.1))  # the cut-off is the upper end
    assert at_the_end["borderline"] is True
    assert at_the_end["reason"].startswith(
        "Borderline: 20/20 = 1, interval 0.839–1 holds the cut-off 1. "
    )
