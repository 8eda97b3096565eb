"""Each per-run criterion of the claims table at, just below and just above its threshold.

Flipping a comparison (``<=`` for ``<``, ``>`` for ``>=``), ``&`` for ``|``, or
dropping the filter of unstable runs makes one of these fail
(experiments/claims/criteria.py; the mutation score is in ``make mutation``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from experiments.claims import criteria as c

EPS = 1e-9
T = 0.5
BELOW, AT, ABOVE = T - EPS, T, T + EPS
VALUES = [BELOW, AT, ABOVE, BELOW, AT, ABOVE, math.nan, math.inf]
STABLE = [True, True, True, False, False, False, True, True]


def _run(name: str, limit: object = T) -> list[bool]:
    return c.CRITERIA[name](np.array(VALUES), np.array(STABLE), limit).tolist()


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        # below, at, above (stable); below, at, above (unstable); NaN, +inf (stable)
        ("stable and <=", [True, True, False, False, False, False, False, False]),
        ("<=", [True, True, False, True, True, False, False, False]),
        ("stable and >", [False, False, True, False, False, False, False, True]),
        ("stable and <", [True, False, False, False, False, False, False, False]),
        ("unstable or >", [False, False, True, True, True, True, False, True]),
        (">", [False, False, True, False, False, True, False, True]),
    ],
)
def test_criterion_at_and_around_its_threshold(name, expected):
    assert _run(name) == expected


def test_within_factor_is_closed_at_both_ends_of_the_band():
    f = 1.25
    v = np.array([1 / f - EPS, 1 / f, 1.0, f, f + EPS, math.nan, math.inf, 0.0])
    got = c.CRITERIA["within a factor"](v, np.ones(v.size, dtype=bool), f).tolist()
    assert got == [False, True, True, True, False, False, False, False]
    # stability does not enter a ratio test
    assert c.CRITERIA["within a factor"](v, np.zeros(v.size, dtype=bool), f).tolist() == got


def test_within_factor_rejects_a_factor_below_one():
    with pytest.raises(ValueError, match="factor"):
        c.CRITERIA["within a factor"]([1.0], [True], 0.8)
    assert c.CRITERIA["within a factor"]([1.0], [True], 1.0).tolist() == [True]


def test_a_per_run_limit_is_compared_run_by_run():
    v = np.array([1.0, 2.0, 3.0])
    lim = np.array([2.0, 2.0, 2.0])
    assert c.CRITERIA["stable and <"](v, [True] * 3, lim).tolist() == [True, False, False]
    assert (
        c.CRITERIA["stable and <"](v, [True] * 3, v).tolist() == [False] * 3
    )  # equal is not better


def test_shapes_must_agree():
    with pytest.raises(ValueError, match="shapes"):
        c.CRITERIA["stable and <="]([1.0, 2.0], [True], 1.0)


def _cstr(**change):
    args = dict(
        stable=[True], in_bounds=[True], offset=[0.5], tau=[0.5], settling=[25.0], settle_max=25.0
    )
    args.update(change)
    return c.cstr_ok(**args).tolist()[0]


def test_cstr_criterion_needs_every_part():
    assert _cstr() is True  # every part exactly at its limit passes
    assert _cstr(stable=[False]) is False
    assert _cstr(in_bounds=[False]) is False
    assert _cstr(offset=[0.5 + EPS]) is False
    assert _cstr(settling=[25.0 + EPS]) is False
    assert _cstr(offset=[math.nan]) is False
    assert _cstr(settling=[math.inf]) is False
    assert _cstr(offset=[0.5 - EPS], settling=[24.0]) is True


def test_cstr_failures_name_what_each_failing_run_misses():
    out = c.cstr_failures(
        ["a", "b", "c", "d"],
        stable=[True, False, True, True],
        in_bounds=[True, True, False, True],
        offset=[0.1, math.inf, 0.6, 0.1],
        tau=0.5,
        settling=[3.0, 3.0, 30.0, 25.0],
        settle_max=25.0,
    )
    assert out == [
        "b: runaway, offset inf K",
        "c: Fi outside its bounds, offset 0.6 K, settling 30",
    ]
    assert c.cstr_failures([], [], [], [], 0.5, [], 25.0) == []


def test_stability_given_as_numbers_and_missing_values():
    """0/1 stability flags (as read from a CSV) act as bools; a missing value never passes."""
    v = [0.1, 0.1, None]
    s01 = [1, 0, 1]
    assert c.CRITERIA["stable and <="](v, s01, T).tolist() == [True, False, False]
    assert c.CRITERIA["unstable or >"](v, s01, T).tolist() == [False, True, False]
    assert c.CRITERIA["stable and >"]([0.9, 0.9, None], s01, T).tolist() == [True, False, False]
    assert c.CRITERIA["stable and <"](v, s01, T).tolist() == [True, False, False]
    assert c.CRITERIA["<="](v, s01, T).tolist() == [True, True, False]
    assert c.CRITERIA[">"]([0.9, 0.1, None], s01, T).tolist() == [True, False, False]
    assert c.CRITERIA["within a factor"]([1.0, None], [1, 0], 1.25).tolist() == [True, False]
    assert c.CRITERIA["within a factor"]([1.0], [1], 2).tolist() == [True]  # an int factor


def test_cstr_criterion_reads_csv_columns():
    """in_bounds comes as 1.0/0.0 floats and unstable flags as 0/1 from the records."""
    got = c.cstr_ok(
        stable=[1, 1, 0, 1],
        in_bounds=[1.0, 0.0, 1.0, 1.0],
        offset=[0.1, 0.1, 0.1, None],
        tau=[0.5, 0.5, 0.5, 0.5],
        settling=[3, 3, 3, 3],
        settle_max=25.0,
    )
    assert got.tolist() == [True, False, False, False]
    assert c.cstr_ok([1], [1.0], [0.1], [None], [3], 25.0).tolist() == [False]
    assert c.cstr_ok([1], [1.0], [0.1], [0.5], [None], 25.0).tolist() == [False]


def test_cstr_failures_at_the_limits_and_from_csv_columns():
    out = c.cstr_failures(
        ["a", "b", "c"],
        stable=[0, 1, 1],
        in_bounds=[1.0, 0.0, 1.0],
        offset=[0.5, 0.5, None],  # exactly at tau: not an offset failure
        tau=[0.5, 0.5, 0.5],
        settling=[25.0, 25.0, None],  # exactly at the limit: not a settling failure
        settle_max=25.0,
    )
    assert out == ["a: runaway", "b: Fi outside its bounds", "c: offset nan K, settling nan"]


def test_cstr_stability_as_floats():
    """Stability read from a CSV column with NaN elsewhere comes as 1.0/0.0 floats."""
    got = c.cstr_ok([1.0, 0.0], [True, True], [0.1, 0.1], 0.5, [3.0, 3.0], 25.0)
    assert got.tolist() == [True, False]
    assert c.cstr_failures(["a", "b"], [1.0, 0.0], [1.0, 1.0], [0.1, 0.1], 0.5, [3, 3], 25.0) == [
        "b: runaway"
    ]
