"""The claims' evidence functions (experiments/claims/evaluate.py) on hand-made per-seed frames.

Each claim's function turns per-seed frames into :class:`Evidence`; here the
frames are small tables whose right answer is known by hand (which tuning is
best, which seeds pass a threshold), so a wrong choice (argmax for argmin, a
mean for a median, the wrong threshold or band) fails a test in milliseconds
instead of only in the 90-second regression. The rows are built with the
claims table's own :func:`build_row`, so every field a row's text needs is
exercised too. With ``tests/test_claims_thresholds.py`` these tests are the
test selection of ``make mutation`` for ``evaluate.py`` (pyproject's
``[tool.mutmut]``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd
import pytest

from experiments.app.schemas import CSTRConfig, GPCConfig, RLSConfig
from experiments.claims import evaluate as ev
from experiments.claims.plan import (
    CSTR_DEAD_ZONES,
    CSTR_NOISE_STD,
    CSTR_TS,
    GPC_LAMBDAS,
    GPC_VARIANTS,
    MISMATCH_CASES,
    NEW_PLANTS,
    NLGPC_LAMBDAS,
    NOISE_FREE,
    RunKey,
    cstr_noise_key,
    cstr_sweep_key,
    gpc_key,
    lambda_key,
    map_best_key,
    mismatch_key,
    new_plant_key,
)
from experiments.claims.rows import build_row
from experiments.claims.table import row
from experiments.claims.thresholds import SIMILAR_FACTOR

N = 4  # seeds of a hand-made frame


def _frame(n: int = N, **cols: Any) -> pd.DataFrame:
    """Per-seed rows: every column the evidence functions read, overridden by ``cols``."""
    base: dict[str, Any] = {
        "seed": np.arange(n),
        "unstable": np.zeros(n, dtype=int),
        "unstable_at": np.full(n, -1),
        "iae": np.full(n, 20.0),
        "iae_post": np.full(n, 10.0),
        "max_abs_offset": np.full(n, 0.02),
        "offset_post": np.full(n, 0.02),
        "mean_offset_post": np.full(n, -0.01),
        "excursion_post": np.full(n, 0.1),
        "max_abs_y": np.full(n, 1.1),
        "max_settling": np.full(n, 5.0),
        "tv_u": np.full(n, 30.0),
        "max_abs_u": np.full(n, 3.0),
        "act_change": np.full(n, 2.0),
        "act_between": np.full(n, 1.0),
        "sat_frac": np.zeros(n),
        "x_clips": np.zeros(n),
        "updates": np.full(n, 190),
        "dead_zone_skips": np.full(n, 10),
        "skips_counted": np.full(n, 10),
        "skips_at_bound": np.zeros(n),
        "in_bounds": np.ones(n, dtype=bool),
        "tau_offset": np.full(n, 0.05),
        "b1_zero": np.full(n, -0.9),
        "orders": ["(2, 1)"] * n,
        "t_post": np.full(n, 50.0),
        "lam": np.full(n, 1e-4),
        "forgetting": np.full(n, 1.0),
        "tau_paper_noise": np.full(n, 0.03),
        "lambda_bias_pred": np.full(n, 0.001),
    }
    for k, v in cols.items():
        base[k] = np.asarray(v) if not isinstance(v, list | np.ndarray) else v
    return pd.DataFrame(base)


def _rows(evidence: dict[str, ev.Evidence]) -> dict[str, dict[str, Any]]:
    return {rid: build_row(row(rid), e) for rid, e in evidence.items()}


# ---------------------------------------------------------------- choosing the best tuning
def test_best_key_is_the_lowest_median_post_start_up_iae() -> None:
    a, b, c, d = (RunKey(x) for x in "abcd")
    frames = {
        a: _frame(3, iae_post=[1.0, 2.0, 100.0]),  # median 2 (its mean, 34, is the worst)
        b: _frame(3, iae_post=[3.0, 3.0, 3.0]),
        c: _frame(3, iae_post=[0.5, math.inf, math.inf]),  # unstable seeds count as inf
        d: _frame(3, iae_post=[2.0, 2.0, 2.0]),  # ties with a
    }
    assert ev.best_key(frames, [a, b, c, d]) == a  # the lowest median, ties to the first
    assert ev.best_key(frames, [d, a]) == d
    assert ev.best_key(frames, [c, b]) == b  # an inf median is worse than any finite one
    assert ev.best_key(frames, [c]) == c


def test_best_lambda_is_chosen_among_the_heavily_penalised_lambdas() -> None:
    medians = dict(zip(GPC_LAMBDAS, [0.1, 5.0, 4.0, 2.0, 2.0, 3.0, 9.0], strict=True))
    frames = {gpc_key("fig4", lam): _frame(3, iae_post=[m] * 3) for lam, m in medians.items()}
    # Table 1's λ (the lowest median here) is not a heavy penalty; 0.1 and 1 tie: the first
    assert ev.best_lambda(frames, "fig4") == 0.1
    frames[gpc_key("fig4", 1e-3)] = _frame(3, iae_post=[1.0] * 3)
    assert ev.best_lambda(frames, "fig4") == 1e-3  # the smallest heavy λ is a candidate too


def test_best_lambda_of_the_summary_is_the_claims_choice() -> None:
    rows = [
        ("model2", 1.0, "selected", 1e-4, 0.5),  # Table 1's λ: not a candidate
        ("model2", 1.0, "selected", 10.0, 3.0),
        ("model2", 1.0, "selected", 1e-3, 1.5),  # the smallest heavy λ is one
        ("model2", 1.0, "selected", 0.01, 4.0),
        ("model2", 0.98, "selected", 100.0, 1.0),  # another forgetting factor
        ("model2", 1.0, "plant", 100.0, 1.0),  # other orders
        ("model3", 1.0, "selected", 1.0, 2.0),
        ("model3", 1.0, "selected", 0.1, 2.0),  # ties with λ = 1: the smaller λ first
        ("model3", 1.0, "selected", 10.0, 2.5),
        ("model3", 1.0, "selected", 0.01, 3.0),  # the first candidate is not the best
    ]
    summary = pd.DataFrame(
        rows, columns=["plant", "forgetting", "orders", "lam", "median_iae_post"]
    )
    assert RLSConfig.forgetting == 1.0 and GPCConfig.orders == "selected"
    assert ev.best_lambda_of_summary(summary, "model2") == 1e-3
    assert ev.best_lambda_of_summary(summary, "model3") == 0.1
    with pytest.raises(KeyError, match="model4: no GPC λ sweep"):
        ev.best_lambda_of_summary(summary, "model4")


def test_tuning_label_names_each_setting_by_its_last_part() -> None:
    key = RunKey("fig4", (("controller.lam", 1.0), ("controller.orders", "plant"), ("x.N2", 6)))
    assert ev._tuning_label(key) == "lam=1, orders=plant, N2=6"
    deep = RunKey("fig4", (("controller.model.nA", 3), ("a.b.c", 0.5)))
    assert ev._tuning_label(deep) == "nA=3, c=0.5"
    assert ev._tuning_label(RunKey("fig4", (("estimator.forgetting", 0.98),))) == "forgetting=0.98"


# ---------------------------------------------------------------- small pieces
def test_median_and_the_unstable_note() -> None:
    assert ev._med([3.0, 1.0, 2.0, 10.0]) == 2.5
    assert ev._g(0.123456) == "0.123"
    df = _frame(unstable=[0, 1, 0, 1], unstable_at=[-1, 3, -1, 7])
    assert ev._stable(df).tolist() == [True, False, True, False]
    assert ev._unstable_note(df) == "2 unstable, at samples [3, 7]"
    assert ev._unstable_note(_frame()) == "0 unstable"


def test_cols_keeps_the_per_seed_columns_in_order() -> None:
    df = _frame().assign(other=1.0)
    out = ev._cols(df.iloc[::-1], ("lam",))
    assert list(out.columns) == [*ev.PER_SEED, "lam"]
    assert list(out.index) == list(range(N)) and out["seed"].tolist() == [3, 2, 1, 0]


def test_offset_and_sign_evidence() -> None:
    df = _frame(
        unstable=[0, 0, 1, 0],
        unstable_at=[-1, -1, 9, -1],
        offset_post=[0.01, 0.06, math.inf, 0.05],
        iae_post=[1.0, 2.0, math.inf, 3.0],
        max_abs_u=[1.0, 2.0, 100.0, 4.0],
        mean_offset_post=[-0.1, 0.2, -0.3, 0.0],
        x_clips=[3, 5, 7, 2],
    )
    off = ev._offset_evidence(df)
    assert off.limit == off.threshold_value == 0.05
    assert off.facts == {
        "unstable_note": "1 unstable, at samples [9]",
        "median_iae_post": 2.5,
        "median_max_abs_u": 3.0,
    }
    r = build_row(row("C2a"), off)
    assert (r["n"], r["n_pass"]) == (4, 2)  # stable and <= τ: 0.01 and 0.05
    sign = ev._sign_evidence(df)
    np.testing.assert_array_equal(sign.values, [-0.1, 0.2, 0.0])  # stable seeds only
    assert list(sign.stable) == [True] * 3
    # negative seeds with an x clip: −0.1 (3 clips); +0.2 is positive and 0.0 is not negative
    assert sign.facts == {"n_x_clipped": 1, "median_x_clips": 3.0}
    r = build_row(row("C2f"), sign)
    assert (r["n"], r["n_pass"]) == (3, 1)


def test_a_threshold_that_differs_within_a_configuration_is_refused() -> None:
    df = _frame(tau_offset=[0.05, 0.05, 0.06, 0.05])
    with pytest.raises(RuntimeError, match=r"^tau_offset: one value per configuration expected"):
        ev._offset_evidence(df)
    many = _frame(tau_offset=[0.01, 0.02, 0.03, 0.04])
    with pytest.raises(RuntimeError, match=r"expected, got 0\.01, 0\.02, 0\.03$"):
        ev._offset_evidence(many)  # the first three values named


# ---------------------------------------------------------------- C1
def _c1_frames(ratios: list[float], act: list[float]) -> dict[RunKey, pd.DataFrame]:
    """NLGPC / GPC ratios ``ratios`` (IAE_post) and ``act`` (input activity at the changes);
    GPC's metrics are 2 everywhere, NLGPC's activity between the changes half of GPC's
    (none at all on the last seed)."""
    n = len(ratios)
    two = np.full(n, 2.0)
    between = np.ones(n)
    between[-1] = 0.0
    return {
        RunKey("fig1"): _frame(
            n,
            iae_post=2 * np.array(ratios),
            iae=8 * np.array(ratios),
            act_change=2 * np.array(act),
            act_between=between,
            tv_u=3 * two,
            offset_post=np.arange(n) / 100,
        ),
        RunKey("fig2"): _frame(
            n, iae_post=two, iae=2 * two, act_change=two, act_between=two, tv_u=two
        ),
        RunKey("fig1", (NOISE_FREE,)): _frame(1, iae_post=[2.6]),
        RunKey("fig2", (NOISE_FREE,)): _frame(1, iae_post=[2.0]),
    }


def test_c1_similar_means_within_a_factor_of_1_25_either_way() -> None:
    """'Similar' (method §11, the claims table): a ratio in [1/1.25, 1.25], ends included."""
    assert SIMILAR_FACTOR == 1.25  # the band docs/method.md and REPORT.md state
    ratios = [1.25, 0.8, 1.24, 0.81, 1.26, 0.79]
    act = [1.01, 1.0, 0.99, 2.0, 3.0, 0.0]
    evidence, sweeps = ev._c1(_c1_frames(ratios, act))
    rows = _rows(evidence)
    assert (rows["C1a"]["n"], rows["C1a"]["n_pass"]) == (6, 4)
    assert rows["C1a"]["threshold"] == "in [0.80, 1.25]"
    assert rows["C1a"]["threshold_value"] == rows["C1c"]["threshold_value"] == 1.25
    # paired ratios: every seed counts (an unstable one through an infinite IAE)
    assert all(evidence[r].stable.all() for r in ("C1a", "C1b", "C1c", "C1d"))
    assert evidence["C1a"].facts == {
        "band_lo": 0.8,
        "band_hi": 1.25,
        "median_iae_post": pytest.approx(2.05),
        "median_iae_post_gpc": 2.0,
        "median_iae_ratio": pytest.approx(2.05),  # whole-run IAE: 8 ratios / 4
    }
    # "more active": strictly more movement than GPC at the changes
    assert rows["C1b"]["n_pass"] == 3 and rows["C1b"]["threshold_value"] == 1.0
    assert evidence["C1b"].facts == {
        "median_act_between": 0.5,
        "median_tv_ratio": 3.0,
        "b1_zero": -0.9,
    }
    assert (rows["C1c"]["n"], rows["C1c"]["n_pass"]) == (1, 0)  # noise-free ratio 1.3
    assert evidence["C1c"].values == pytest.approx([1.3])
    assert evidence["C1c"].facts["median_ratio_noisy"] == pytest.approx(1.025)
    # C1d: the excess near the changes over the excess between them, > 1; no movement at
    # all (0/0) is no evidence either way and fails
    expected = np.array(act[:-1]) / 0.5
    np.testing.assert_allclose(evidence["C1d"].values[:-1], expected)
    assert np.isnan(evidence["C1d"].values[-1])
    assert rows["C1d"]["n_pass"] == 5 and rows["C1d"]["threshold_value"] == 1.0
    assert evidence["C1d"].facts == {"median_act_change": 1.005, "median_act_between": 0.5}
    sweep = sweeps["c1_model1"]
    assert list(sweep.columns) == [
        "seed",
        "iae_post_nlgpc",
        "iae_post_gpc",
        "iae_post_ratio",
        "iae_nlgpc",
        "iae_gpc",
        "act_change_nlgpc",
        "act_change_gpc",
        "act_change_ratio",
        "act_between_ratio",
        "tv_u_ratio",
        "offset_post_nlgpc",
        "offset_post_gpc",
    ]
    np.testing.assert_allclose(sweep["iae_post_ratio"], ratios)
    np.testing.assert_allclose(sweep["act_change_ratio"], act)
    np.testing.assert_allclose(sweep["act_between_ratio"], [0.5] * 5 + [0.0])
    np.testing.assert_allclose(sweep["tv_u_ratio"], 3.0)
    np.testing.assert_allclose(sweep["iae_nlgpc"], 8 * np.array(ratios))
    np.testing.assert_allclose(sweep["offset_post_nlgpc"], np.arange(6) / 100)
    assert sweep["offset_post_gpc"].eq(0.02).all() and sweep["iae_gpc"].eq(4.0).all()
    assert sweep["seed"].tolist() == list(range(6))


def test_c1_needs_paired_seeds() -> None:
    frames = _c1_frames([1.0, 1.0], [1.0, 1.0])
    frames[RunKey("fig2")] = _frame(2, seed=[0, 5])
    with pytest.raises(RuntimeError, match=r"^C1: NLGPC and GPC runs are not paired by seed$"):
        ev._c1(frames)


# ---------------------------------------------------------------- C2 (C3 alike)
def _c2_frames() -> dict[RunKey, pd.DataFrame]:
    frames: dict[RunKey, pd.DataFrame] = {}
    frames[RunKey("fig3")] = _frame(
        iae_post=[4.0, 10.0, 9.0, 7.0],
        offset_post=[0.01, 0.02, 0.2, 0.03],
        mean_offset_post=[-0.01, -0.02, 0.01, -0.03],
        x_clips=[1, 0, 2, 4],
    )
    meds = dict(zip(GPC_LAMBDAS, [50.0, 30.0, 20.0, 9.0, 12.0, 15.0, 40.0], strict=True))
    offs = dict(zip(GPC_LAMBDAS, [0.5, 0.4, 0.3, 0.2, 0.11, 0.12, 0.13], strict=True))
    for lam in GPC_LAMBDAS:
        frames[gpc_key("fig4", lam)] = _frame(iae_post=[meds[lam]] * N, offset_post=[offs[lam]] * N)
    frames[gpc_key("fig4", GPC_LAMBDAS[0])] = _frame(  # loosely tuned: Table 1's λ
        unstable=[1, 0, 0, 0],
        unstable_at=[3, -1, -1, -1],
        excursion_post=[math.inf, 0.99, 1.01, 3.0],
        iae_post=[math.inf, 10.0, 10.0, 10.0],
        max_abs_u=[100.0, 5.0, 6.0, 7.0],
    )
    frames[gpc_key("fig4", 1e-3)] = frames[gpc_key("fig4", 1e-3)].assign(
        unstable=[1, 0, 0, 0], unstable_at=[0, -1, -1, -1]
    )  # left the envelope at sample 0
    frames[gpc_key("fig4", 0.1)] = _frame(iae_post=[8.0, 12.0, 9.0, 8.9], unstable=[0, 0, 0, 1])
    for v in GPC_VARIANTS:
        frames[gpc_key("fig4", 0.1, v)] = _frame(iae_post=[20.0] * N)
    best = next(iter(GPC_VARIANTS))
    frames[gpc_key("fig4", 0.1, best)] = _frame(
        iae_post=[5.0] * N,
        offset_post=[0.1, 0.01, 0.2, 0.06],
        unstable=[0, 0, 1, 0],
        mean_offset_post=[0.05, 0.0, 0.1, 0.02],
    )
    for key, df in frames.items():  # the tuning columns the records carry
        if key.get("controller.lam") is not None:
            frames[key] = df.assign(
                lam=key.get("controller.lam"),
                forgetting=key.get("estimator.forgetting", 1.0),
                orders=key.get("controller.orders", "selected"),
            )
    frames[map_best_key("C2")] = _frame(
        iae_post=[8.0, 20.0, 7.0, 9.0], unstable=[0, 1, 0, 0], offset_post=[0.04, 0.3, 0.06, 0.07]
    )
    return frames


def test_c2_rows_from_hand_made_runs() -> None:
    frames = _c2_frames()
    evidence, sweeps = ev._c23("C2", frames)
    rows = _rows(evidence)
    n_pass = {rid: r["n_pass"] for rid, r in rows.items()}
    assert n_pass == {
        "C2a": 3,  # stable with offset <= 0.05
        "C2b": 3,  # one unstable, excursions above one range 1.01 and 3; 0.99 below
        "C2c": 2,  # λ = 0.1 stable and below the loose run's IAE: 8 < inf, 9 < 10
        "C2d": 2,  # IAE ratio to NLGPC 8/4 = 2 and 8.9/7 = 1.27 above 1.25; 1.2, 1 not
        "C2e": 2,  # the best-tuned GPC (a variant): stable and offset > 0.05: 0.1, 0.06
        "C2f": 3,  # NLGPC's negative mean offsets
        "C2d-map": 3,  # ratios 2, 2 (an unstable seed counts too), 1.29 above 1.25; 0.78 not
        "C2e-map": 2,  # stable seeds with offset > 0.05: 0.06, 0.07
    }
    assert rows["C2b"]["threshold"] == "unstable or > 1"
    assert math.isnan(rows["C2c"]["threshold_value"])  # a per-seed limit: no one number
    np.testing.assert_array_equal(evidence["C2c"].limit, [math.inf, 10.0, 10.0, 10.0])
    facts = {rid: e.facts for rid, e in evidence.items()}
    assert facts["C2b"] == {
        "lam_loose": GPC_LAMBDAS[0],
        "orders": "selected",
        "n_unstable": 1,
        "median_unstable_at": "3",
        "t_post": 50.0,
        "median_max_abs_u": 6.5,
        "u_bound": 100.0,
    }
    assert facts["C2c"] == {"lam": 0.1, "lam_loose": GPC_LAMBDAS[0], "n_stable": 3}
    assert facts["C2d"] == {"lam": 0.1, "median_iae_post_gpc": 8.95, "median_iae_post": 8.0}
    assert evidence["C2d"].stable.all() and evidence["C2d-map"].stable.all()  # paired: all
    assert facts["C2e"] == {
        "best_tuning": "lam=0.1, forgetting=0.98",
        "n_grid": len(GPC_LAMBDAS) + len(GPC_VARIANTS),
        "larger_lambda_offsets": "λ = 1: 0.11, λ = 10: 0.12, λ = 100: 0.13",
        "median_offset_nlgpc": 0.025,
        "median_mean_offset": 0.035,
    }
    assert facts["C2f"] == {"n_x_clipped": 2, "median_x_clips": 1.5}
    assert facts["C2d-map"]["map_tuning"].startswith("lam=1, N2=3, Nu=1")
    assert facts["C2d-map"]["n_unstable_gpc"] == facts["C2e-map"]["n_unstable_gpc"] == 1
    per_seed = sweeps["c2_model2"]
    assert per_seed.groupby("tuning", sort=False).size().to_dict() == {
        "Table 1": N,
        "lam=0.0001": N,
        "lam=0.1 (best λ)": N,
        "lam=0.1, forgetting=0.98 (best tuned)": N,
        f"{facts['C2d-map']['map_tuning']} (tuning map)": N,
    }
    assert per_seed["controller"].tolist() == ["nlgpc"] * N + ["gpc"] * 4 * N
    assert per_seed.index.equals(pd.RangeIndex(5 * N))


def test_c2_without_unstable_loose_runs_says_so() -> None:
    frames = _c2_frames()
    frames[gpc_key("fig4", GPC_LAMBDAS[0])] = _frame(excursion_post=[0.5, 2.0, 0.5, 0.5])
    evidence, _ = ev._c23("C2", frames)
    assert evidence["C2b"].facts["median_unstable_at"] == "-"
    assert evidence["C2e"].facts["best_tuning"] == "lam=0.1, forgetting=0.98"
    frames[gpc_key("fig4", 100.0)] = _frame(iae_post=[1.0] * N)  # now the best λ is the largest
    evidence, _ = ev._c23(
        "C2", {**frames, **{gpc_key("fig4", 100.0, v): _frame() for v in GPC_VARIANTS}}
    )
    assert evidence["C2e"].facts["larger_lambda_offsets"] == "no larger λ"


def test_gpc_sweep_summarises_every_lambda_run() -> None:
    frames = dict(reversed(_c2_frames().items()))  # the summary is sorted, whatever the order
    frames[RunKey("fig4", (("controller.lam", 1.0),), "map")] = _frame()  # a group: left out
    frames[RunKey("fig4")] = _frame()  # no λ setting: left out
    out = ev.gpc_sweep(frames, ["C2"])
    full = out["gpc_tuning_summary"]
    assert len(full) == len(GPC_LAMBDAS) + len(GPC_VARIANTS) and full["n"].eq(N).all()
    front = ["plant", "lam", "forgetting", "orders"]
    assert full.index.equals(pd.RangeIndex(len(full)))
    assert full[front].equals(full[front].sort_values(front, ignore_index=True))
    variants = full[(full["forgetting"] != 1.0) | (full["orders"] != "selected")]
    assert variants["lam"].eq(0.1).all() and len(variants) == len(GPC_VARIANTS)
    summary = full.drop(variants.index).set_index("lam")
    assert len(summary) == len(GPC_LAMBDAS)
    loose = summary.loc[GPC_LAMBDAS[0]]
    assert loose["stable_frac"] == 0.75 and loose["median_unstable_at"] == 3.0
    assert summary.loc[1e-3, "median_unstable_at"] == 0.0  # unstable at sample 0 counts
    assert summary.loc[1.0, "median_unstable_at"] == -1  # no unstable seed
    assert summary.loc[0.1, "median_iae_post"] == pytest.approx(8.95)
    assert summary.loc[0.1, "q10_iae_post"] == pytest.approx(8.27)
    assert summary.loc[0.1, "q90_iae_post"] == pytest.approx(11.1)
    assert summary.loc[1e-3, "median_offset_post"] == 0.4
    assert loose["median_excursion_post"] == pytest.approx(2.005)
    assert summary.loc[1.0, "median_max_abs_y"] == 1.1
    per_seed = out["gpc_lambda"]
    assert list(per_seed.columns[:4]) == front
    assert len(per_seed) == N * len(full) and set(per_seed["plant"]) == {"model2"}
    assert per_seed.index.equals(pd.RangeIndex(len(per_seed)))
    assert ev.gpc_sweep(frames, ["C1"]) == {}
    # a later claim alone: the sweep of its plant only
    m4 = {gpc_key("model4_gpc", lam): _frame(lam=lam) for lam in GPC_LAMBDAS}
    out4 = ev.gpc_sweep({**frames, **m4}, ["C4"])
    assert set(out4["gpc_lambda"]["plant"]) == {"model4"}
    assert len(out4["gpc_tuning_summary"]) == len(GPC_LAMBDAS)


# ---------------------------------------------------------------- C4, C5, C7
def test_c4_rows() -> None:
    frames = {RunKey("fig7"): _frame(offset_post=[0.01, 0.02, 0.03, 0.5])}
    meds = dict(zip(GPC_LAMBDAS, [9.0, 8.0, 7.0, 6.0, 5.0, 6.0, 7.0], strict=True))
    for lam, m in meds.items():
        frames[gpc_key("model4_gpc", lam)] = _frame(iae_post=[m] * N)
    frames[gpc_key("model4_gpc", GPC_LAMBDAS[0])] = _frame(unstable=[1, 1, 1, 0])
    frames[gpc_key("model4_gpc", 1.0)] = _frame(iae_post=[5.0] * N, unstable=[0, 1, 0, 0])
    evidence, sweeps = ev._c4(frames)
    rows = _rows(evidence)
    assert rows["C4a"]["n_pass"] == 3 and rows["C4b"]["n_pass"] == 4
    f = evidence["C4a"].facts
    assert (f["n_unstable_gpc"], f["n_gpc"], f["lam_gpc"], f["n_stable_gpc_best"]) == (3, N, 1.0, 3)
    assert f["median_iae_post_gpc_best"] == 5.0
    assert sweeps["c4_model4"]["controller"].tolist() == ["nlgpc"] * N + ["gpc"] * N
    assert sweeps["c4_model4"].index.equals(pd.RangeIndex(2 * N))


def test_c5_rows() -> None:
    frames: dict[RunKey, pd.DataFrame] = {}
    for i, case in enumerate(MISMATCH_CASES):
        frames[mismatch_key(case)] = _frame(
            unstable=[0, 0, 0, int(i == 0)],
            offset_post=[0.01, 0.04, 0.06, 0.5],
            x_clips=[0, 2, 4, 6],
        )
        nf = math.inf if i == 1 else 0.001 * (i + 1)
        frames[mismatch_key(case, noise_free=True)] = _frame(1, offset_post=[nf])
    for lam in NLGPC_LAMBDAS:
        frames[lambda_key(lam)] = _frame(1, offset_post=[lam / 10], lambda_bias_pred=[lam / 9])
    frames[lambda_key(1.0)] = frames[lambda_key(1.0)].assign(unstable=1)
    evidence, sweeps = ev._c5(frames)
    rows = _rows(evidence)
    assert (rows["C5a"]["n"], rows["C5a"]["n_pass"]) == (3, 2)  # the unstable seed left out
    assert (rows["C5b"]["n"], rows["C5b"]["n_pass"]) == (4, 2)
    assert evidence["C5a"].stable.all() and evidence["C5a"].stable.size == 3  # stable seeds
    fa, fb = evidence["C5a"].facts, evidence["C5b"].facts
    assert fa["case_text"] == next(iter(MISMATCH_CASES.values()))[0]
    assert (fa["n_unstable"], fa["n_runs"], fa["median_x_clips"]) == (1, N, 3.0)
    assert fa["noise_free_offset"] == "offset 0.001" and fb["noise_free_offset"] == "unstable"
    lam_ev = evidence["C5λ"]
    assert lam_ev.limit == 0.03  # model 1's noise threshold at the paper's noise
    assert rows["C5λ"]["n_pass"] == 4  # 1e-5 … 0.01 below 0.03, 0.1 not
    assert lam_ev.facts["measured"] == "1e-05, 0.0001, 0.001, 0.01, 0.1"
    assert lam_ev.facts["predicted"].startswith("1.11e-05, 0.000111")
    assert lam_ev.facts["monotone"] == "growing"
    assert lam_ev.facts["lambdas"] == list(NLGPC_LAMBDAS)
    assert list(lam_ev.stable) == [True] * 4 + [False]
    bias = sweeps["nlgpc_lambda_bias"]
    assert list(bias.columns) == [
        "lam",
        "offset_post",
        "predicted_bias",
        "max_abs_offset",
        "iae",
        "unstable",
    ]
    assert bias["lam"].tolist() == list(NLGPC_LAMBDAS)
    mismatch = sweeps["c5_mismatch"]
    assert mismatch["case"].tolist() == [c for c in MISMATCH_CASES for _ in range(N)]
    assert mismatch.index.equals(pd.RangeIndex(N * len(MISMATCH_CASES)))
    assert sweeps["c5_noise_free"]["case"].tolist() == list(MISMATCH_CASES)
    assert sweeps["c5_noise_free"].index.equals(pd.RangeIndex(len(MISMATCH_CASES)))
    assert bias.index.equals(pd.RangeIndex(len(NLGPC_LAMBDAS)))
    frames[lambda_key(NLGPC_LAMBDAS[2])] = _frame(1, offset_post=[1e-4])  # equal to the last
    assert ev._c5(frames)[0]["C5λ"].facts["monotone"] == "not monotone"


def test_a_case_without_a_row_letter_is_an_error(monkeypatch: pytest.MonkeyPatch) -> None:
    """Five rows C5a–e and C7a–e: a sixth case fails loudly instead of being dropped."""
    extra = {**MISMATCH_CASES, "sixth": MISMATCH_CASES["model2_first_order_A"]}
    monkeypatch.setattr(ev, "MISMATCH_CASES", extra)
    frames = {mismatch_key(c): _frame() for c in MISMATCH_CASES}
    frames.update({mismatch_key(c, noise_free=True): _frame(1) for c in MISMATCH_CASES})
    frames.update({lambda_key(lam): _frame(1) for lam in NLGPC_LAMBDAS})
    with pytest.raises(ValueError, match="zip"):
        ev._c5(frames)
    plants = {**NEW_PLANTS, "sixth": NEW_PLANTS["high_nB"]}
    monkeypatch.setattr(ev, "NEW_PLANTS", plants)
    with pytest.raises(ValueError, match="zip"):
        ev._c7({new_plant_key(c): _frame() for c in NEW_PLANTS})


def test_c7_rows() -> None:
    frames = {new_plant_key(c): _frame(offset_post=[0.01, 0.2, 0.03, 0.04]) for c in NEW_PLANTS}
    evidence, sweeps = ev._c7(frames)
    rows = _rows(evidence)
    assert [rows[f"C7{x}"]["n_pass"] for x in "abcde"] == [3] * 5
    assert evidence["C7c"].facts["case_text"] == list(NEW_PLANTS.values())[2][0]
    assert sweeps["c7_plants"]["case"].tolist() == [c for c in NEW_PLANTS for _ in range(N)]
    assert sweeps["c7_plants"].index.equals(pd.RangeIndex(N * len(NEW_PLANTS)))


# ---------------------------------------------------------------- C6
def _c6_frames() -> dict[RunKey, pd.DataFrame]:
    ok = {"offset_post": [0.1], "tau_offset": [0.5], "max_settling": [10.0]}
    frames = {RunKey("fig8"): _frame(1, **ok)}
    frames[cstr_noise_key()] = _frame(
        offset_post=[0.1, 0.2, 0.6, 0.3],  # passes: the first only (settled at 25)
        tau_offset=[0.5] * N,
        max_settling=[25.0, 26.0, 10.0, 10.0],
        in_bounds=[True, True, True, False],
        sat_frac=[0.1, 0.2, 0.3, 0.4],
        dead_zone_skips=[1, 2, 3, 4],
        skips_at_bound=[0, 1, 1, 2],
    )
    frames[cstr_noise_key(dead_zone=0.0)] = _frame(offset_post=[0.1] * N, tau_offset=[0.5] * N)
    for ts in CSTR_TS:
        for dz in CSTR_DEAD_ZONES:
            bad = ts == 4.0 or dz == 1e-2
            frames[cstr_sweep_key(ts, dz)] = _frame(
                1,
                in_bounds=[not (ts == 4.0 and dz == RLSConfig.dead_zone)],
                offset_post=[0.9 if bad else 0.1],
                tau_offset=[0.5],
                max_settling=[30.0 if (ts, dz) == (0.25, RLSConfig.dead_zone) else 10.0],
                skips_counted=[10 * (1 + CSTR_DEAD_ZONES.index(dz))],
                skips_at_bound=[ts],
            )
    return frames


def test_c6_rows() -> None:
    evidence, sweeps = ev._c6(_c6_frames())
    rows = _rows(evidence)
    # C6b: settled within half a segment (25 samples) and in bounds and within 0.5 K
    assert rows["C6a"]["n_pass"] == 1
    assert (rows["C6b"]["n"], rows["C6b"]["n_pass"]) == (4, 1)
    assert rows["C6c"]["n_pass"] == N
    assert (rows["C6d"]["n"], rows["C6d"]["n_pass"]) == (len(CSTR_TS), len(CSTR_TS) - 2)
    assert (rows["C6e"]["n"], rows["C6e"]["n_pass"]) == (3, 2)
    b = evidence["C6b"].facts
    assert b["settle_max"] == 25.0 == 0.5 * 50  # CSTR_SETTLE_FRACTION of the period
    assert (b["median_settling"], b["median_iae_post"], b["n_in_bounds"]) == (17.5, 10.0, 3)
    assert b["median_sat_pct"] == pytest.approx(25.0)
    assert (b["median_skips"], b["median_skips_at_bound"], b["noise_std"]) == (2.5, 1.0, 0.1)
    assert b["median_x_clips"] == 0.0
    assert CSTR_NOISE_STD == 0.1
    d, e = evidence["C6d"].facts, evidence["C6e"].facts
    assert d["ts_grid"] == list(CSTR_TS) and e["dz_grid"] == list(CSTR_DEAD_ZONES)
    assert (
        d["failures"] == "Ts_min=0.25: settling 30; Ts_min=4: Fi outside its bounds, offset 0.9 K"
    )
    assert e["failures"] == "dead_zone=0.01: offset 0.9 K"  # at Ts = 1 min
    assert e["skips_by_dead_zone"] == "δ=0: 1 of 10, δ=0.001: 1 of 20, δ=0.01: 1 of 30"
    assert list(evidence["C6b"].stable) == [True] * N and evidence["C6b"].limit == 0.5
    sweep = sweeps["cstr_ts_dead_zone"]
    assert list(sweep.columns[:2]) == ["Ts_min", "dead_zone"]
    assert sweep["Ts_min"].is_monotonic_increasing and len(sweep) == 15
    assert sweep.index.equals(pd.RangeIndex(15))
    c6 = sweeps["c6_cstr"]
    assert c6["noise_std"].tolist() == [0.0] + [CSTR_NOISE_STD] * 2 * N
    assert c6["dead_zone"].tolist() == [RLSConfig.dead_zone] * (1 + N) + [0.0] * N
    assert c6.index.equals(pd.RangeIndex(1 + 2 * N))
    assert CSTRConfig.Ts_min in CSTR_TS


def test_c6_with_no_failure_says_none() -> None:
    frames = _c6_frames()
    for ts in CSTR_TS:
        for dz in CSTR_DEAD_ZONES:
            frames[cstr_sweep_key(ts, dz)] = _frame(1, offset_post=[0.1], tau_offset=[0.5])
    evidence, _ = ev._c6(frames)
    assert evidence["C6d"].facts["failures"] == evidence["C6e"].facts["failures"] == "none"
