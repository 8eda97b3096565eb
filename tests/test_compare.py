"""The metrics regression check of `make test` (experiments/compare.py)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from experiments.compare import ATOL, RTOL, compare
from experiments.io import RESULTS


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
