"""The GPC tuning map (experiments/studies/tuning_map.py) and its post-start-up metrics."""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest

from experiments.app.build import run_config
from experiments.app.compose import compose_config
from experiments.app.post import finite_median, t_post
from experiments.app.progress import stage
from experiments.studies import tuning_map as tm


def test_grid_has_at_least_200_tunings_per_model() -> None:
    n = tm.n_tunings()
    assert n >= 200
    assert {st.Nu for st in tm.structurals()} == {1, 2}
    lams = tm.GRID["lam"]
    assert min(lams) == pytest.approx(1e-4) and max(lams) == pytest.approx(10.0)
    assert np.allclose(np.diff(np.log10(lams)), np.diff(np.log10(lams))[0])  # log-spaced


def test_rows_equal_single_runs() -> None:
    """A row of the map is the median over the single runs with that tuning."""
    st = tm.Structural(N2=3, Nu=1, T=(1.0, -0.8), orders="plant")
    seeds = [0, 1, 2]
    rows = pd.DataFrame(tm.run_tuning("model2", st, seeds))
    assert len(rows) == len(tm.GRID["forgetting"]) * len(tm.GRID["lam"])
    row = rows[(rows["lam"] == 1.0) & (rows["forgetting"] == 0.98)].iloc[0]
    base = compose_config(
        ["plant=model2", "controller=gpc", *st.overrides(), "controller.lam=1.0",
         "estimator.forgetting=0.98"]
    )  # fmt: skip
    iae = []
    for s in seeds:
        cfg = base.copy()
        cfg.seed = s
        res, _ = run_config(cfg)
        t0 = t_post(res.schedule)
        iae.append(math.inf if res.unstable else float(np.abs(res.w - res.y)[t0:].sum()))
    assert row["median_iae_post"] == pytest.approx(float(np.median(iae)), rel=1e-9)
    assert row["unstable_frac"] == pytest.approx(np.mean([math.isinf(v) for v in iae]))
    assert row["nA"] == 2 and row["nB"] == 1  # the plant's linear part


def test_best_tuning_needs_every_seed_stable() -> None:
    df = pd.DataFrame(
        {
            "model": ["m", "m", "m"],
            "unstable_frac": [0.3, 0.0, 0.0],
            "median_iae_post": [1.0, 3.0, 2.0],
        }
    )
    best = tm.best_tunings(df)
    assert best["median_iae_post"].tolist() == [2.0]
    df["unstable_frac"] = 0.5
    assert tm.best_tunings(df)["median_iae_post"].tolist() == [1.0]


def test_finite_median_counts_inf_as_worst() -> None:
    assert finite_median([1.0, 2.0, math.inf]) == 2.0
    assert math.isinf(finite_median([1.0, math.inf, math.inf]))
    assert math.isnan(finite_median([math.nan]))


def test_frontier_trades_lost_seeds_for_iae() -> None:
    from experiments.studies.tuning_map import best_tunings, frontier

    df = pd.DataFrame(
        {
            "model": ["m"] * 3,
            "N2": [3, 6, 10],
            "Nu": [1, 1, 1],
            "T": ["1", "1", "1"],
            "orders": ["selected"] * 3,
            "forgetting": [1.0] * 3,
            "lam": [1.0, 1.0, 1.0],
            "unstable_frac": [0.0, 0.05, 0.4],
            "median_iae_post": [30.0, 20.0, 10.0],
            "median_offset_post": [0.1, 0.05, 0.02],
        }
    )
    f = frontier(df, caps=(0.0, 0.1, 0.5))
    assert list(f["N2"]) == [3, 6, 10]
    assert list(f["n_tunings"]) == [1, 2, 3]
    # the cap-0 row is the best tuning of best_tunings
    assert f.iloc[0]["N2"] == best_tunings(df).iloc[0]["N2"]
    # the committed map: the IAE falls (never rises) as more lost seeds are allowed
    from experiments.app.io import RESULTS

    committed = frontier(pd.read_csv(RESULTS / "gpc_tuning_map.csv"))
    for _, g in committed.groupby("model"):
        assert (g["median_iae_post"].diff().dropna() <= 0).all()
    # the committed frontier (what the report reads) is the committed map's
    stored = pd.read_csv(RESULTS / "gpc_tuning_frontier.csv")
    pd.testing.assert_frame_equal(stored, committed, check_dtype=False, rtol=1e-9)


def test_the_map_shows_its_progress(monkeypatch, capsys) -> None:
    """``python -m experiments.studies.tuning_map`` is minutes of work: it says how far it
    has come on stderr (issue 27), a line per tenth of the tunings, and stdout stays clean."""
    monkeypatch.setenv("NLGPC_PROGRESS", "log")
    monkeypatch.setattr(tm, "_task", lambda task: [{"model": task[0]}])
    df = tm.tuning_map(seeds=[0], jobs=1)
    out, err = capsys.readouterr()
    n = len(tm.MODELS) * len(tm.structurals())
    assert len(df) == n and out == ""
    lines = err.splitlines()
    assert lines[-1].startswith(f"tuning map: tunings: {n}/{n} (100%), ")
    assert 10 <= len(lines) <= 11


def test_a_stage_says_when_it_starts_and_how_long_it_took(monkeypatch, capsys) -> None:
    monkeypatch.setenv("NLGPC_PROGRESS", "log")
    with stage("report: drawing"):
        print("inside")
    out, err = capsys.readouterr()
    assert out == "inside\n"
    first, last = err.splitlines()
    assert first == "report: drawing …" and re.fullmatch(r"report: drawing, \d+\.\d s", last)
    monkeypatch.setenv("NLGPC_PROGRESS", "off")
    with stage("quiet"):
        pass
    assert capsys.readouterr().err == ""
