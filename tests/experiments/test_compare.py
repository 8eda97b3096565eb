"""The metrics regression check of `make test` (experiments/checks/compare.py)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from experiments.app.io import RESULTS
from experiments.checks.compare import ATOL, RTOL, compare


def _reference() -> pd.DataFrame:
    return pd.read_csv(RESULTS / "metrics.csv")


def test_identical_metrics_report_nothing() -> None:
    ref = _reference()
    assert compare(ref, ref.copy()).empty


def test_round_off_within_tolerance_is_listed_but_not_beyond() -> None:
    ref = _reference()
    new = ref.copy()
    i = new.index[new["name"] == "fig1"][0]
    new.loc[i, "iae"] = ref.loc[i, "iae"] * (1 + RTOL / 10)
    table = compare(ref, new)
    assert table["metric"].tolist() == ["iae"]
    assert not table["beyond"].any()


def test_a_moved_metric_is_beyond_tolerance_with_old_new_and_difference() -> None:
    ref = _reference()
    new = ref.copy()
    i = new.index[new["name"] == "fig3"][0]
    new.loc[i, "max_abs_offset"] = ref.loc[i, "max_abs_offset"] + 100 * ATOL + 1e-3
    table = compare(ref, new)
    row = table.set_index("metric").loc["max_abs_offset"]
    assert bool(row["beyond"]) and row["name"] == "fig3"
    assert np.isclose(float(row["new"]) - float(row["old"]), float(row["diff"]))


def test_stability_flips_and_missing_runs_are_beyond_tolerance() -> None:
    ref = _reference()
    unstable = ref.copy()
    j = unstable.index[unstable["name"] == "fig4"][0]
    unstable.loc[j, "iae"] = 12.5  # was inf: the loop no longer blows up
    assert compare(ref, unstable)["beyond"].all()
    dropped = ref[ref["name"] != "fig8"]
    table = compare(ref, dropped)
    assert table["beyond"].all() and "fig8" in table["name"].tolist()


# --- claims.csv -------------------------------------------------------------------------------

from experiments.checks.compare import TEXT_RTOL, compare_claims, text_close  # noqa: E402


def _claims() -> pd.DataFrame:
    return pd.DataFrame(
        {
            "claim": ["C2", "C2a", "C2f"],
            "kind": ["summary", "claim", "finding"],
            "statement": ["Model 2: as stated", "Model 2: NLGPC controls well", "sign"],
            "median": [np.nan, 0.0313, -0.0192],
            "n": [220, 20, 20],
            "n_pass": [4, 20, 20],
            "threshold": ["all of C2a reproduced", "stable and <= 0.0887", "sign test p < 0.05"],
            "threshold_value": [np.nan, 0.0887, 0.05],
            "counted": [False, True, False],
            "verdict": ["partly", "reproduced", "finding: systematic"],
            "reason": ["C2a reproduced", "20/20 seeds within 0.0887 (median 15.4)", "p = 1.9e-06"],
        }
    )


def test_identical_claims_report_nothing() -> None:
    assert compare_claims(_claims(), _claims()).empty


def test_a_flipped_verdict_is_beyond_tolerance() -> None:
    new = _claims()
    new.loc[1, "verdict"] = "partly"
    table = compare_claims(_claims(), new)
    assert table[["name", "metric", "old", "new"]].values.tolist() == [
        ["C2a", "verdict", "reproduced", "partly"]
    ]
    assert table["beyond"].all()


def test_a_count_or_counted_flag_that_moves_is_beyond_tolerance() -> None:
    for col, value in (("n_pass", 19), ("counted", False), ("kind", "finding")):
        new = _claims()
        new.loc[1, col] = value
        assert compare_claims(_claims(), new)["beyond"].all(), col


def test_numbers_of_claims_move_within_the_metrics_tolerance() -> None:
    new = _claims()
    new.loc[1, "median"] = 0.0313 * (1 + RTOL / 10)
    table = compare_claims(_claims(), new)
    assert table["metric"].tolist() == ["median"] and not table["beyond"].any()
    new.loc[1, "median"] = 0.0313 * (1 + 1e-3)
    assert compare_claims(_claims(), new)["beyond"].all()


def test_reasons_compare_words_exactly_and_printed_numbers_to_their_resolution() -> None:
    a = "20/20 seeds within 0.0887 (median 15.4)"
    assert text_close(a, a)
    assert text_close(a, "20/20 seeds within 0.0888 (median 15.4)")  # last printed digit
    assert not text_close(a, "19/20 seeds within 0.0887 (median 15.4)")
    assert not text_close(a, "20/20 seeds within 0.0887 (median 16.4)")
    assert not text_close(a, "20/20 seeds beyond 0.0887 (median 15.4)")
    assert not text_close(a, "20/20 seeds within 0.0887 (median 15.4, 3)")
    assert text_close("p = 1.9e-06, inf", "p = 1.9e-06, inf")
    assert not text_close("offset inf", "offset 0.5")
    assert TEXT_RTOL < 0.01
    new = _claims()
    new.loc[1, "reason"] = "20/20 seeds within 0.0888 (median 15.4)"
    table = compare_claims(_claims(), new)
    assert table["metric"].tolist() == ["reason"] and not table["beyond"].any()
    new.loc[1, "reason"] = "18/20 seeds within 0.0887 (median 15.4)"
    assert compare_claims(_claims(), new)["beyond"].all()


def test_a_missing_claim_row_is_beyond_tolerance() -> None:
    table = compare_claims(_claims(), _claims().iloc[:2])
    assert table["beyond"].all() and table["name"].tolist() == ["C2f"]


def test_keys_of_two_types_are_two_rows_not_an_error() -> None:
    """A garbage file's keys may not be text: 1 and "1" name different rows (the keyed
    merge runs on objects), both beyond tolerance, and nothing raises."""
    a = pd.DataFrame({"name": [1, 2], "iae": [1.0, 2.0]})
    b = pd.DataFrame({"name": ["1", "2"], "iae": [1.0, 2.0]})
    table = compare(a, b)
    assert table["metric"].eq("(row)").all() and len(table) == 4 and table["beyond"].all()


def test_the_diff_lists_each_moved_value_once_in_row_then_column_order() -> None:
    """The vectorised diff keeps the old cell-by-cell order: rows sorted by key, columns
    by name within a row, a row one side lacks at its key's place."""
    ref = _reference()
    new = ref.copy()
    for name, col in (("fig3", "tv_u"), ("fig1", "iae"), ("fig3", "iae")):
        i = new.index[new["name"] == name][0]
        new.loc[i, col] = float(ref.loc[i, col]) + 1.0
    new = new[new["name"] != "fig2"]
    table = compare(ref, new)
    assert table[["name", "metric"]].values.tolist() == [
        ["fig1", "iae"], ["fig2", "(row)"], ["fig3", "iae"], ["fig3", "tv_u"]
    ]  # fmt: skip


@pytest.mark.parametrize("seed", range(4))
def test_beyond_tolerance_agrees_with_pandas_testing_on_the_metrics(seed: int) -> None:
    """pandas' own tolerance comparison as an oracle: a metrics table with a few numbers
    moved far beyond or well within (rtol, atol) fails :func:`pandas.testing.
    assert_frame_equal` exactly when the diff has a row beyond tolerance, and the diff
    names every moved value (pandas names only the first column that differs)."""
    rng = np.random.default_rng(seed)
    ref = _reference()
    new = ref.copy()
    cols = [c for c in ref.columns if pd.api.types.is_float_dtype(ref[c])]
    cells = []
    for _ in range(3):
        i, c = int(rng.integers(len(ref))), str(rng.choice(cols))
        if not np.isfinite(ref.loc[i, c]) or (i, c) in cells:
            continue
        far = bool(rng.integers(2)) or seed == 0
        step = 1e-2 * ref.loc[i, c] + 1e-3 if far else RTOL / 100 * ref.loc[i, c]
        new.loc[i, c] = ref.loc[i, c] + step
        cells.append((i, c))
    table = compare(ref, new)
    try:
        pd.testing.assert_frame_equal(ref, new, check_exact=False, rtol=RTOL, atol=ATOL)
        pandas_fails = False
    except AssertionError:
        pandas_fails = True
    assert pandas_fails == bool(table["beyond"].any())
    moved = {(ref.loc[i, "name"], c) for i, c in cells if new.loc[i, c] != ref.loc[i, c]}
    assert set(zip(table["name"], table["metric"], strict=True)) == moved
