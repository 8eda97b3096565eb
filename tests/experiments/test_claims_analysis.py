"""The analysis's own choices (experiments/claims/analysis.py, method §11.1): thresholds,
windows and the floor, applied to stored per-seed records; the same for both controllers."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from experiments.claims.analysis import (
    ANALYSIS_IDS,
    ANALYSIS_SWITCHES,
    CLOSED_LOOP,
    DEFAULT,
    WINDOWS,
    Analysis,
    Taus,
    closed_loop_reference,
    closed_loop_tau,
    max_offsets,
    mean_offsets,
)
from experiments.claims.verdict import Cuts

NAN = math.nan


def _frame(segs, unstable=None, **cols) -> pd.DataFrame:  # type: ignore[no-untyped-def]
    n = len(segs)
    base = {
        "segs": segs,
        "unstable": [0] * n if unstable is None else unstable,
        "t_post": [50] * n,
        "offset_post": [NAN] * n,
        "mean_offset_post": [NAN] * n,
    }
    base.update(cols)
    return pd.DataFrame(base)


def test_every_choice_has_options_with_reasons_and_the_default_first() -> None:
    assert Analysis() == DEFAULT and WINDOWS[0] == 10
    assert {s.ledger for s in ANALYSIS_SWITCHES} == set(ANALYSIS_IDS)
    for s in ANALYSIS_SWITCHES:
        assert s.analysis != DEFAULT and len(s.reason) > 20, s.label
    assert len({s.label for s in ANALYSIS_SWITCHES}) == len(ANALYSIS_SWITCHES)
    with pytest.raises(ValueError, match="window"):
        Analysis(window=7)
    with pytest.raises(ValueError, match="threshold"):
        Analysis(threshold="median")
    with pytest.raises(ValueError, match="floor"):
        Analysis(floor="none")


def test_offsets_of_another_window_from_the_stored_segments() -> None:
    # one run, three segments: the start-up (t = 0, left out) and two after t_post = 50
    segs = [
        ((0, 1.0, (0.9, 0.9, 0.9)), (50, 0.0, (-0.02, -0.05, 0.01)), (100, 1.0, (0.03, 0.01, NAN)))
    ]
    df = _frame(segs, offset_post=[0.03], mean_offset_post=[0.005])
    assert max_offsets(df, DEFAULT)[0] == 0.03  # the stored metric itself
    assert max_offsets(df, Analysis(window=5))[0] == pytest.approx(0.05)
    assert max_offsets(df, Analysis(window=20))[0] == pytest.approx(0.01)  # NaN: unmeasured
    assert mean_offsets(df, Analysis(window=5))[0] == pytest.approx(-0.02)
    floor = {0.0: 0.04, 1.0: 0.0}.get
    assert max_offsets(df, DEFAULT, first=50, floor=floor)[0] == pytest.approx(0.03)
    assert max_offsets(df, Analysis(window=5), first=50, floor=floor)[0] == pytest.approx(0.01)
    unstable = _frame([()], unstable=[1])
    assert max_offsets(unstable, Analysis(window=5))[0] == math.inf
    assert math.isnan(mean_offsets(unstable, Analysis(window=5))[0])


def test_closed_loop_threshold_is_the_reference_loops_99th_percentile_scaled() -> None:
    offs = np.linspace(0.0, 0.0198, 100)
    assert closed_loop_reference(np.append(offs, [np.inf])) == pytest.approx(
        np.quantile(offs, 0.99)
    )
    assert math.isnan(closed_loop_reference(np.array([np.inf])))
    # a plant whose open-loop τ is twice the reference's gets twice the closed-loop figure
    assert closed_loop_tau(0.015, 0.1774, 0.0887, 1.0) == pytest.approx(0.03)
    assert closed_loop_tau(0.001, 0.0887, 0.0887, 1.0) == 0.01  # the 1 % floor
    with pytest.raises(ValueError, match="reference"):
        closed_loop_tau(math.nan, 0.1, 0.1, 1.0)


def test_one_threshold_for_both_controllers_and_the_cstr_band_unchanged() -> None:
    """X1 closed_loop: the reference (GPC on model 1) sets one τ per plant; NLGPC and GPC on
    that plant get the same number; the CSTR keeps its 5 % band."""
    ref = _frame(
        [[(50, 0.0, (x, x, x))] for x in np.linspace(0.001, 0.02, 200)],
        offset_post=np.linspace(0.001, 0.02, 200),
        tau_w10=0.0887,
        tau_w5=0.12,
        tau_w20=0.065,
    )
    taus = Taus.of(Analysis(threshold=CLOSED_LOOP), ref)
    nlgpc = pd.DataFrame({"tau_w10": [0.0887], "tau_band": [0.0], "setpoint_span": [1.0]})
    gpc = nlgpc.copy()
    cstr = pd.DataFrame({"tau_w10": [0.5], "tau_band": [1.0], "setpoint_span": [10.0]})
    assert taus(nlgpc) == taus(gpc) == pytest.approx(taus.reference)
    assert taus.reference < 0.0887
    assert taus(cstr) == 0.5
    assert Taus.of(DEFAULT, None)(nlgpc) == 0.0887
    with pytest.raises(ValueError, match="C1"):
        Taus.of(Analysis(threshold=CLOSED_LOOP), None)


def test_cuts_of_the_analysis_reach_the_rule() -> None:
    loose = next(s for s in ANALYSIS_SWITCHES if s.option == "cuts=0.8/0.2").analysis
    assert loose.cuts == Cuts(0.8, 0.2) and loose.threshold == DEFAULT.threshold
