"""The robustness labels of experiments/claims/robust.py on a hand-made multiverse: the
exact text of a label (its readings, their order and separators), a summary's union with
its counted rows, the unknown labels, and the flips read back from a label."""

from __future__ import annotations

import pandas as pd

from experiments.claims.robust import (
    NOT_RUN,
    ROBUST,
    apply_labels,
    counted_rows,
    flips,
    flips_by_claim,
    flips_of,
    labels,
    one_at_a_time,
)

# (ledger, option, claim, kind, counted, verdict, default)
_ROWS = [
    ("default", "default", "C1", "summary", True, "partly", True),
    ("default", "default", "C1a", "sub", True, "reproduced", True),
    ("default", "default", "C1b", "sub", True, "reproduced", True),
    ("default", "default", "C1c", "sub", False, "reproduced", True),
    ("default", "default", "C2a", "sub", True, "reproduced", True),
    ("A2", "period=100", "C1", "summary", True, "partly", False),
    ("A2", "period=100", "C1a", "sub", True, "not reproduced", False),
    ("A2", "period=100", "C1b", "sub", True, "partly", False),
    ("A2", "period=100", "C1c", "sub", False, "partly", False),
    ("A2", "period=100", "C2a", "sub", True, "partly", False),
    ("X4", "floor=zero", "C1", "summary", True, "reproduced", False),
    ("X4", "floor=zero", "C1a", "sub", True, "reproduced", False),
    ("X4", "floor=zero", "C1b", "sub", True, "reproduced", False),
    ("X4", "floor=zero", "C1c", "sub", False, "reproduced", False),
    ("X4", "floor=zero", "C2a", "sub", True, "not reproduced", False),
    ("joint", "P1[A4,A6]", "C2a", "sub", True, "refuted", False),
]


def _mv() -> pd.DataFrame:
    cols = ["ledger", "option", "claim", "kind", "counted", "verdict", "default"]
    df = pd.DataFrame(_ROWS, columns=cols)
    df["n"], df["n_pass"] = 10, 5
    return df


def test_a_label_names_every_reading_that_moves_the_row_in_order() -> None:
    lab = labels(_mv())
    assert lab["C2a"] == (
        "reproduced",
        "A2 period=100 → partly; X4 floor=zero → not reproduced",  # the joint reading: no part
    )
    assert lab["C1c"] == ("reproduced", "A2 period=100 → partly")  # not counted: its own label


def test_a_summary_names_the_counted_rows_a_reading_moves() -> None:
    # A2 keeps C1 partly but moves its counted rows C1a and C1b (not C1c: not counted)
    verdict, text = labels(_mv())["C1"]
    assert verdict == "partly"
    assert text == (
        "A2 period=100 → partly (via C1a not reproduced, C1b partly); X4 floor=zero → reproduced"
    )
    assert counted_rows(_mv(), "C1") == ["C1a", "C1b"]


def test_a_row_no_reading_moves_is_robust_and_the_unknowns() -> None:
    mv = _mv()
    mv = mv[~((mv["claim"] == "C1c") & (mv["ledger"] == "A2"))]
    assert labels(mv)["C1c"] == ("reproduced", ROBUST)
    table = pd.DataFrame({"claim": ["C1c", "C2a", "C9"], "verdict": ["reproduced", "partly", "x"]})
    got = list(apply_labels(table, mv)["robust"])
    assert got[0] == ROBUST
    assert got[1] == "unknown: the multiverse's default reading gives reproduced (make multiverse)"
    assert got[2] == "unknown: not a row of the multiverse (make multiverse)"
    assert set(apply_labels(table, None)["robust"]) == {NOT_RUN}


def test_the_flips_read_back_from_a_label_and_from_the_table() -> None:
    text = labels(_mv())["C1"][1]
    assert flips_of(text) == [("A2 period=100", "partly"), ("X4 floor=zero", "reproduced")]
    assert flips_of(ROBUST) == [] and flips_of("unknown: anything") == []
    assert len(one_at_a_time(_mv())) == len(_mv()) - 1
    f = flips(_mv())
    assert list(f.columns) == [
        "ledger", "option", "claim", "default_verdict", "verdict", "n", "n_pass"
    ]  # fmt: skip
    assert flips_by_claim(_mv())["C2a"] == ["A2 period=100", "X4 floor=zero"]
    assert flips_by_claim(_mv())["C1b"] == ["A2 period=100"]
