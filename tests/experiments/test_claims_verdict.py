"""The verdict rule (experiments/claims/verdict.py): cut-offs, summaries, findings, recompute."""

from __future__ import annotations

import io
import math

import pandas as pd
import pytest

from experiments.claims import verdict as v


@pytest.mark.parametrize(
    ("n_pass", "n", "expected"),
    [
        (20, 20, v.REPRODUCED),
        (18, 20, v.REPRODUCED),  # 0.9: the boundary belongs to "reproduced"
        (17, 20, v.PARTLY),
        (10, 20, v.PARTLY),
        (3, 20, v.PARTLY),
        (2, 20, v.NOT_REPRODUCED),  # 0.1: the boundary belongs to "not reproduced"
        (0, 20, v.NOT_REPRODUCED),
        (0, 0, v.NOT_TESTABLE),  # no run to judge: the premise is not met
        (1, 1, v.REPRODUCED),
        (0, 1, v.NOT_REPRODUCED),
        (9, 10, v.REPRODUCED),
        (1, 10, v.NOT_REPRODUCED),
        (89, 100, v.PARTLY),
        (11, 100, v.PARTLY),
    ],
)
def test_fraction_rule_cut_offs(n_pass, n, expected):
    assert v.fraction_verdict(n_pass, n) == expected


@pytest.mark.parametrize(("n_pass", "n"), [(-1, 5), (6, 5), (1, 0)])
def test_fraction_rule_rejects_impossible_counts(n_pass, n):
    with pytest.raises(ValueError, match="n_pass"):
        v.fraction_verdict(n_pass, n)
    assert v.fraction_verdict(5, 5) == v.REPRODUCED and v.fraction_verdict(0, 5) == v.NOT_REPRODUCED


def test_combine_all_none_or_some():
    R, P, N = v.REPRODUCED, v.PARTLY, v.NOT_REPRODUCED
    assert v.combine([R, R]) == R
    assert v.combine([R]) == R
    assert v.combine([N, N]) == N
    assert v.combine([R, N]) == P
    assert v.combine([P, P]) == P
    assert v.combine([N, P]) == P
    assert v.combine([R, P]) == P
    assert v.combine([]) == v.NOT_TESTABLE
    assert v.combine(iter([R, R])) == R  # any iterable, read once
    T = v.NOT_TESTABLE  # left out: the summary is over the testable sub-claims
    assert v.combine([R, T]) == R
    assert v.combine([N, T, N]) == N
    assert v.combine([T, T]) == T


def test_sign_test_p_values():
    # 20 of 20 one-signed: p = 2 / 2^20; 10 of 20: p = 1; n = 0: undefined.
    assert v.sign_test_p(20, 20) == pytest.approx(2.0 / 2**20)
    assert v.sign_test_p(0, 20) == pytest.approx(2.0 / 2**20)
    assert v.sign_test_p(10, 20) == pytest.approx(1.0)
    assert math.isnan(v.sign_test_p(0, 0))
    # 15 of 20: p = 0.0414 (< 0.05), 14 of 20: p = 0.115 (>= 0.05)
    assert v.sign_test_p(15, 20) == pytest.approx(0.04138946533203125)
    assert v.sign_test_p(14, 20) == pytest.approx(0.11531829833984375)


def test_sign_verdict_on_both_sides_of_the_level():
    assert v.sign_verdict(15, 20) == v.SYSTEMATIC
    assert v.sign_verdict(5, 20) == v.SYSTEMATIC
    assert v.sign_verdict(14, 20) == v.NOT_SYSTEMATIC
    assert v.sign_verdict(6, 20) == v.NOT_SYSTEMATIC
    assert v.sign_verdict(0, 0) == v.NOT_TESTABLE
    # the level is the argument: p = 0.0414 is systematic at 0.05, not at 0.0414 (strict)
    assert v.sign_verdict(15, 20, 0.04138946533203125) == v.NOT_SYSTEMATIC
    assert v.sign_verdict(15, 20, 0.0414) == v.SYSTEMATIC
    assert v.sign_verdict(14, 20, 0.2) == v.SYSTEMATIC
    assert v.SIGN_TEST_P == 0.05


def test_all_runs_rule():
    assert v.all_runs_verdict(5, 5) == v.HOLDS
    assert v.all_runs_verdict(4, 5) == v.DOES_NOT_HOLD
    assert v.all_runs_verdict(0, 5) == v.DOES_NOT_HOLD
    assert v.all_runs_verdict(0, 0) == v.NOT_TESTABLE
    assert v.all_runs_verdict(1, 1) == v.HOLDS


def test_row_verdict_dispatches_on_the_rule():
    assert v.row_verdict(v.FRACTION, 18, 20) == v.REPRODUCED
    assert v.row_verdict(v.FRACTION, 17, 20) == v.PARTLY
    assert v.row_verdict(v.SIGN_TEST, 15, 20, 0.05) == v.SYSTEMATIC
    assert v.row_verdict(v.SIGN_TEST, 15, 20, 0.01) == v.NOT_SYSTEMATIC
    assert v.row_verdict(v.ALL_RUNS, 4, 4) == v.HOLDS
    assert v.row_verdict(v.ALL_RUNS, 3, 4) == v.DOES_NOT_HOLD
    with pytest.raises(ValueError, match="rule"):
        v.row_verdict(v.SUMMARY, 1, 1)
    with pytest.raises(
        ValueError,
        match=r"rule: must be one of \['fraction', 'sign test', 'all runs'\], got 'majority'",
    ):
        v.row_verdict("majority", 1, 1)


def _row(claim, rule, n_pass, n, verdict, counted=True, threshold_value=math.nan):
    return {
        "claim": claim,
        "rule": rule,
        "n_pass": n_pass,
        "n": n,
        "verdict": verdict,
        "counted": counted,
        "threshold_value": threshold_value,
    }


def test_recompute_a_table_with_every_rule():
    rows = [
        _row("C9", v.SUMMARY, 1, 60, "?", counted=False),
        _row("C9a", v.FRACTION, 18, 20, v.REPRODUCED),
        _row("C9b", v.FRACTION, 2, 20, v.NOT_REPRODUCED, counted="False"),
        _row("C9c", v.SIGN_TEST, 20, 20, v.SYSTEMATIC, counted=False, threshold_value=0.05),
        _row("C9d", v.ALL_RUNS, 5, 5, v.HOLDS, counted="false"),
        _row("C8", v.SUMMARY, 0, 20, "?", counted=False),
        _row("C8a", v.FRACTION, 17, 20, v.PARTLY, counted="True"),
        _row("C8b", v.FRACTION, 18, 20, v.REPRODUCED, counted=1),
        _row("C88", v.FRACTION, 0, 20, v.NOT_REPRODUCED),  # not a sub-claim of C8: 2 longer
    ]
    got = v.recompute(rows)
    # C9: only C9a counted (C9b's "False" read as false) → reproduced; C8: partly
    assert got == [
        v.REPRODUCED,
        v.REPRODUCED,
        v.NOT_REPRODUCED,
        v.SYSTEMATIC,
        v.HOLDS,
        v.PARTLY,
        v.PARTLY,
        v.REPRODUCED,
        v.NOT_REPRODUCED,
    ]
    rows[2]["counted"] = "true"  # C9b now counted: reproduced + not reproduced → partly
    assert v.recompute(rows)[0] == v.PARTLY
    rows[2]["counted"] = "yes"
    assert v.recompute(rows)[0] == v.PARTLY
    rows[2]["counted"] = "1"
    assert v.recompute(rows)[0] == v.PARTLY
    rows[2]["counted"] = " TRUE "
    assert v.recompute(rows)[0] == v.PARTLY
    rows[2]["counted"] = "0"
    assert v.recompute(rows)[0] == v.REPRODUCED


def test_recompute_summary_without_counted_rows():
    rows = [
        _row("C1", v.SUMMARY, 0, 1, "?", counted=False),
        _row("C1a", v.FRACTION, 1, 1, v.REPRODUCED, counted=False),
    ]
    assert v.recompute(rows) == [v.NOT_TESTABLE, v.REPRODUCED]


def test_every_committed_verdict_follows_from_its_own_columns():
    """results/claims.csv: recompute every verdict from n, n_pass, threshold_value, rule,
    counted (and a summary's sub-claim rows) alone, with the one rule of verdict.py."""
    import pandas as pd

    from experiments.app.io import RESULTS
    from experiments.claims import COLUMNS
    from experiments.claims.headline import HEADLINE_COLUMNS

    df = pd.read_csv(RESULTS / "claims.csv")
    assert list(df.columns) == COLUMNS + HEADLINE_COLUMNS
    rows = df.to_dict("records")
    assert v.recompute(rows) == df["verdict"].tolist()
    assert set(df["rule"]) <= set(v.RULES)
    assert (df["n_pass"] <= df["n"]).all()
    # a flipped verdict in a copy is caught
    flipped = [dict(r) for r in rows]
    i = next(k for k, r in enumerate(flipped) if r["verdict"] == v.REPRODUCED)
    flipped[i]["verdict"] = v.PARTLY
    assert v.recompute(flipped)[i] != flipped[i]["verdict"]


# --- the Wilson score interval -----------------------------------------------------------------


@pytest.mark.parametrize(
    "k, n, lo, hi",
    [
        # Newcombe (1998), Stat. Med. 17:857, Table I, method 3 (Wilson score, no correction)
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0, 0.1611),
        (1, 29, 0.0061, 0.1718),
    ],
)
def test_wilson_interval_against_published_values(k, n, lo, hi):
    got = v.wilson_interval(k, n)
    assert got == pytest.approx((lo, hi), abs=1e-4)


@pytest.mark.parametrize("k, n", [(0, 1), (18, 20), (20, 20), (177, 200), (3, 200), (100, 200)])
def test_wilson_interval_is_the_closed_form_and_the_score_tests_edge(k, n):
    """scipy's interval (what wilson_interval returns) against Wilson's closed form, and
    each end is where the score test |p̂ − p| / √(p(1 − p)/n) reaches z."""
    z = 1.959963984540054  # the standard normal's 97.5 % quantile
    p = k / n
    centre, denom = p + z * z / (2 * n), 1 + z * z / n
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    lo, hi = v.wilson_interval(k, n)
    assert (lo, hi) == pytest.approx(((centre - half) / denom, (centre + half) / denom), abs=1e-15)
    for end in (lo, hi):
        if 0.0 < end < 1.0:
            assert abs(p - end) / math.sqrt(end * (1 - end) / n) == pytest.approx(z, rel=1e-12)


def test_wilson_interval_bounds_and_bad_counts():
    for k in range(0, 21):
        lo, hi = v.wilson_interval(k, 20)
        assert 0.0 <= lo <= k / 20 <= hi <= 1.0
    assert v.wilson_interval(0, 20)[0] == 0.0 and v.wilson_interval(20, 20)[1] == 1.0
    assert all(math.isnan(x) for x in v.wilson_interval(0, 0))
    with pytest.raises(ValueError, match="n_pass"):
        v.wilson_interval(3, 2)
    # more seeds, a narrower interval at the same fraction
    w20, w200 = (b - a for a, b in (v.wilson_interval(18, 20), v.wilson_interval(180, 200)))
    assert w200 < w20 / 2


def test_wilson_interval_ends_are_exact_at_none_and_all_passing():
    """0/n and n/n give exactly 0 and 1: the closed form alone misses them by rounding
    for 93 (lower end) and 145 (upper end) of the seed counts 1 … 300 (4.9e-17 at n = 3)."""
    for n in range(1, 301):
        assert v.wilson_interval(0, n)[0] == 0.0 and v.wilson_interval(n, n)[1] == 1.0
    for k, n in ((-1, 5), (0, -1), (-2, -1)):
        with pytest.raises(ValueError, match="n_pass"):
            v.wilson_interval(k, n)


def test_committed_intervals_follow_from_n_and_n_pass():
    """results/claims.csv: ci_low, ci_high of every non-summary row are Wilson's of n_pass/n."""
    import pandas as pd

    from experiments.app.io import RESULTS

    df = pd.read_csv(RESULTS / "claims.csv")
    for r in df.to_dict("records"):
        if r["rule"] == v.SUMMARY or r["n"] == 0 or r["deterministic"]:
            # a deterministic row's runs do not depend on the seed: no interval to give
            assert math.isnan(r["ci_low"]) and math.isnan(r["ci_high"]), r["claim"]
            continue
        lo, hi = v.wilson_interval(int(r["n_pass"]), int(r["n"]))
        assert (r["ci_low"], r["ci_high"]) == pytest.approx((lo, hi), rel=1e-8), r["claim"]


def test_committed_borderline_and_not_testable_rows_follow_from_their_numbers():
    """results/claims.csv: ``borderline`` is the Wilson rule (a summary: rests on one), a
    row with n = 0 is not testable and says why, a deterministic row counts one run."""
    import pandas as pd

    from experiments.app.io import RESULTS

    df = pd.read_csv(RESULTS / "claims.csv")
    rows = df.to_dict("records")
    for r in rows:
        if r["rule"] == v.FRACTION:
            want = not r["deterministic"] and v.borderline(int(r["n_pass"]), int(r["n"]))
            assert bool(r["borderline"]) == want, r["claim"]
            assert r["reason"].startswith("Borderline") == want, r["claim"]
        if r["n"] == 0 and r["rule"] != v.SUMMARY:
            assert r["verdict"] == v.NOT_TESTABLE and r["reason"].startswith("Not testable")
        if r["rule"] == v.SUMMARY:
            subs = [s for s in rows if s["claim"].startswith(r["claim"])
                    and len(s["claim"]) == len(r["claim"]) + 1]  # fmt: skip
            assert bool(r["borderline"]) == bool(v.summary_rests_on(subs)), r["claim"]
    assert "0/0" not in " ".join(df["reason"])


# --- cut-offs, borderline rows, summaries that rest on them --------------------------------------


def test_other_cut_offs_move_the_verdicts_at_their_own_boundaries():
    loose, strict = v.Cuts(0.8, 0.2), v.Cuts(0.95, 0.05)
    assert v.fraction_verdict(16, 20, loose) == v.REPRODUCED
    assert v.fraction_verdict(15, 20, loose) == v.PARTLY
    assert v.fraction_verdict(4, 20, loose) == v.NOT_REPRODUCED
    assert v.fraction_verdict(18, 20, strict) == v.PARTLY
    assert v.fraction_verdict(19, 20, strict) == v.REPRODUCED
    assert v.fraction_verdict(1, 20, strict) == v.NOT_REPRODUCED
    assert v.fraction_verdict(2, 20, strict) == v.PARTLY
    assert v.row_verdict(v.FRACTION, 16, 20, cuts=loose) == v.REPRODUCED
    rows = [_row("C9a", v.FRACTION, 16, 20, v.REPRODUCED)]
    assert v.recompute(rows, loose) == [v.REPRODUCED]
    assert v.recompute(rows) == [v.PARTLY]
    with pytest.raises(ValueError, match="cuts"):
        v.Cuts(0.1, 0.9)


def test_borderline_is_a_wilson_interval_holding_a_cut_off():
    # C6b's 180/200 = 0.9 exactly: the interval 0.851–0.934 holds 0.9
    assert v.borderline(180, 200)
    assert v.neighbour(180, 200) == v.PARTLY
    # 199/200: interval 0.972–0.999, clear of 0.9
    assert not v.borderline(199, 200)
    assert v.neighbour(199, 200) is None
    # 23/200 = 0.115 (partly): the interval 0.078–0.167 holds 0.1, the other side is "not
    # reproduced"
    assert v.borderline(23, 200) and v.neighbour(23, 200) == v.NOT_REPRODUCED
    # 17/20 = 0.85 (partly), interval 0.64–0.95 holds 0.9: it could be reproduced
    assert v.neighbour(17, 20) == v.REPRODUCED
    assert not v.borderline(0, 0)
    lo, hi = v.wilson_interval(180, 200)
    assert lo < 0.9 < hi


def test_a_summary_rests_on_a_borderline_row_only_when_moving_it_moves_the_summary():
    def sub(claim, n_pass, n, counted=True):
        verdict = v.fraction_verdict(n_pass, n)
        return {"claim": claim, "rule": v.FRACTION, "n_pass": n_pass, "n": n,
                "verdict": verdict, "counted": counted,
                "borderline": v.borderline(n_pass, n)}  # fmt: skip

    # C6: C6a clear, C6b on the cut-off: the summary "reproduced" rests on C6b
    assert v.summary_rests_on([sub("C6a", 200, 200), sub("C6b", 180, 200)]) == ["C6b"]
    # C7: two partly rows: moving either to reproduced leaves the other partly
    assert v.summary_rests_on([sub("C7a", 177, 200), sub("C7e", 175, 200)]) == []
    # an uncounted borderline row does not count
    assert v.summary_rests_on([sub("C6a", 200, 200), sub("C6c", 180, 200, False)]) == []


def test_cuts_accept_their_bounds_and_refuse_beyond_them():
    assert v.Cuts(0.9, 0.0).not_reproduced == 0.0  # the lowest not-reproduced cut-off
    assert v.Cuts(1.0, 0.1).reproduced == 1.0  # the highest reproduced one
    for bad in ((0.5, 0.5), (1.5, 0.1), (0.9, -0.1)):
        with pytest.raises(ValueError) as e:
            v.Cuts(*bad)
        assert str(e.value) == (
            f"cuts: must satisfy 0 <= not_reproduced < reproduced <= 1, got {bad[1]:g}, {bad[0]:g}"
        )


def test_wilson_interval_at_another_confidence_is_its_closed_form():
    from scipy.stats import norm

    k, n, conf = 7, 10, 0.5
    z, p = norm.ppf((1 + conf) / 2), k / n
    centre, half = p + z**2 / (2 * n), z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2))
    lo, hi = ((centre - half) / (1 + z**2 / n), (centre + half) / (1 + z**2 / n))
    assert v.wilson_interval(k, n, confidence=conf) == pytest.approx((lo, hi), rel=1e-12)
    assert v.wilson_interval(k, n, confidence=conf)[0] > v.wilson_interval(k, n)[0]


def test_a_cut_off_at_an_end_of_the_interval_is_held():
    # 0 of 20: the interval is [0, 0.161]; a not-reproduced cut-off at 0 is its lower end
    at_zero = v.Cuts(0.9, 0.0)
    assert v.wilson_interval(0, 20)[0] == 0.0
    assert v.borderline(0, 20, at_zero) and v.neighbour(0, 20, at_zero) == v.PARTLY
    # 20 of 20: [0.839, 1]; a reproduced cut-off at 1 is its upper end
    at_one = v.Cuts(1.0, 0.1)
    assert v.borderline(20, 20, at_one) and v.neighbour(20, 20, at_one) == v.PARTLY
    # one run that passed: [0.21, 1] holds 0.9
    assert v.borderline(1, 1) and v.neighbour(1, 1) == v.PARTLY
    # the cuts given, not the default ones: [0.839, 1] holds 0.9 but not 0.8
    assert v.neighbour(20, 20) == v.PARTLY
    assert not v.borderline(20, 20, v.Cuts(0.8, 0.1))
    assert v.neighbour(20, 20, v.Cuts(0.8, 0.1)) is None


def test_a_summary_rests_only_on_fraction_rows_and_keeps_the_others_verdicts():
    def sub(claim, verdict, rule=v.FRACTION, n_pass=200, n=200, edge=False):
        return {"claim": claim, "rule": rule, "n_pass": n_pass, "n": n,
                "verdict": verdict, "counted": True, "borderline": edge}  # fmt: skip

    # C4a reproduced, C4c partly at 17/20 (could be reproduced): moving C4c makes the
    # summary reproduced, because C4a stays reproduced
    assert v.summary_rests_on([sub("C4a", v.REPRODUCED), sub("C4c", v.PARTLY, n_pass=17, n=20,
                                                           edge=True)]) == ["C4c"]  # fmt: skip
    # a sign-test row flagged borderline is no fraction: the summary rests on nothing
    sign = sub("C4s", v.PARTLY, rule=v.SIGN_TEST, n_pass=17, n=20, edge=True)
    assert v.summary_rests_on([sub("C4a", v.REPRODUCED), sign]) == []


@pytest.mark.parametrize(
    ("cell", "want"),
    [
        (True, True), (False, False), (1, True), (0, False), (1.0, True), (0.0, False),
        ("True", True), ("False", False), (" true ", True), ("FALSE", False), ("1", True),
        ("0", False), ("yes", True), ("", False), (float("nan"), False), (None, False),
    ],
)  # fmt: skip
def test_a_flag_cell_reads_the_string_false_and_nan_as_false(cell: object, want: bool) -> None:
    assert v.is_true(cell) is want
    assert v.true_cells(pd.Series([cell], dtype=object)).tolist() == [want]


def test_true_cells_of_a_csv_read_as_text_differs_from_astype_bool() -> None:
    col = pd.read_csv(io.StringIO("counted\nTrue\nFalse\n\n"), dtype=str, skip_blank_lines=False)
    flags = col["counted"]
    assert flags.astype(bool).tolist() == [True, True, True]  # the bug it replaces
    assert v.true_cells(flags).tolist() == [True, False, False]
