"""The claims' evidence functions (each claim's module in experiments/claims/) on hand-made
per-seed frames.

Each claim's function turns per-seed frames into :class:`Evidence`, judged by a
:class:`~experiments.claims.evidence.Judge` (the analysis of method §11.1 and its
offset thresholds); here the frames are small tables whose right answer is known
by hand (which tuning is best, which seeds pass a threshold), so a wrong choice
(argmax for argmin, a mean for a median, the wrong threshold, window or band, one
controller judged differently from the other) fails a test in milliseconds
instead of only in the 90-second regression. The rows are built with the claims
table's own :func:`build_row`, so every field a row's text needs is exercised
too. With ``tests/experiments/test_claims_thresholds.py`` these tests are the test selection
of ``make mutation`` for ``evaluate.py`` (pyproject's ``[tool.mutmut]``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd
import pytest

from experiments.app.schemas import CSTRConfig, GPCConfig, RLSConfig
from experiments.claims import disturbance as disturbance_claims
from experiments.claims import evaluate as ev
from experiments.claims import evidence as common
from experiments.claims import (
    good_on_bilinear,
    good_on_cstr,
    gpc_fails_on_hammerstein,
    no_steady_state_error,
    not_restricted,
    similar_on_linear,
)
from experiments.claims.analysis import CLOSED_LOOP, DEFAULT, WINDOWS, Analysis, Taus
from experiments.claims.disturbance import DISTURBANCE_GROUP
from experiments.claims.evaluate import plan_stage1
from experiments.claims.good_on_cstr import (
    CSTR_DEAD_ZONES,
    CSTR_NOISE_STD,
    CSTR_TS,
    cstr_noise_key,
    cstr_sweep_key,
)
from experiments.claims.keys import NOISE_FREE, RunKey, Task
from experiments.claims.no_steady_state_error import (
    MISMATCH_CASES,
    NLGPC_LAMBDAS,
    lambda_key,
    mismatch_key,
)
from experiments.claims.not_restricted import NEW_PLANTS, new_plant_key
from experiments.claims.plan import (
    GPC_LAMBDAS,
    GPC_VARIANTS,
    PERSIST_GROUP,
    gpc_key,
    map_best_key,
    map_best_settings,
    map_key_of,
    persist_key,
    persist_keys,
)
from experiments.claims.power import detectable
from experiments.claims.rows import COLUMNS, Evidence, build_row
from experiments.claims.table import ROWS, row
from experiments.claims.thresholds import SIMILAR_FACTOR
from experiments.claims.verdict import NOT_TESTABLE, PARTLY, REPRODUCED, SUMMARY, Cuts

N = 4  # seeds of a hand-made frame
# The default analysis: the stored 10-sample offsets, the open-loop threshold tau_w10
J = common.Judge(DEFAULT, Taus.of(DEFAULT, None))
# Another window (X2): the 5-sample offsets of the stored segments, tau_w5
J5 = common.Judge(Analysis(window=5), Taus.of(Analysis(window=5), None))
# The closed-loop threshold (X1): a reference loop's 0.04 at a reference tau of 0.1, so a
# configuration whose open-loop tau_w10 is 0.05 gets 0.04 * 0.05 / 0.1 = 0.02
CLOSED = Analysis(threshold=CLOSED_LOOP)
JC = common.Judge(CLOSED, Taus(CLOSED, reference=0.04, reference_tau=0.1))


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
        "status": ["ok"] * n,
        "b1_zero": np.full(n, -0.9),
        "orders": ["(2, 1)"] * n,
        "t_post": np.full(n, 50.0),
        "lam": np.full(n, 1e-4),
        "forgetting": np.full(n, 1.0),
        "tau_paper_noise": np.full(n, 0.03),
        "lambda_bias_pred": np.full(n, 0.001),
        "deterministic": np.zeros(n, dtype=bool),
        # the open-loop thresholds per window (X2), at the run's noise and at the paper's
        "tau_w10": np.full(n, 0.05),
        "tau_w5": np.full(n, 0.07),
        "tau_w20": np.full(n, 0.04),
        "tau_paper_w10": np.full(n, 0.03),
        "tau_paper_w5": np.full(n, 0.035),
        "tau_paper_w20": np.full(n, 0.025),
        "tau_band": np.zeros(n),
        "setpoint_span": np.ones(n),
        "segs": [()] * n,  # no stored segment: another window than the default sees none
    }
    for k, v in cols.items():
        base[k] = np.asarray(v) if not isinstance(v, list | np.ndarray) else v
    return pd.DataFrame(base)


def _segs(w5: Sequence[float], w10: Sequence[float] | None = None) -> list[Any]:
    """One post-start-up segment per seed (start 50, level 1) with these signed offsets for
    the 5-sample window (and the 10-sample one, NaN if not given; 20 samples: NaN)."""
    w10 = [math.nan] * len(w5) if w10 is None else w10
    out = []
    for a, b in zip(w5, w10, strict=True):
        offs = {5: a, 10: b, 20: math.nan}
        out.append(((0, 0.0, (9.0, 9.0, 9.0)), (50, 1.0, tuple(offs[w] for w in WINDOWS))))
    return out


def _rows(evidence: dict[str, Evidence]) -> dict[str, dict[str, Any]]:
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
    assert (
        gpc_fails_on_hammerstein.best_key(frames, [a, b, c, d]) == a
    )  # the lowest median, ties to the first
    assert gpc_fails_on_hammerstein.best_key(frames, [d, a]) == d
    assert (
        gpc_fails_on_hammerstein.best_key(frames, [c, b]) == b
    )  # an inf median is worse than any finite one
    assert gpc_fails_on_hammerstein.best_key(frames, [c]) == c


def test_best_lambda_is_chosen_among_the_heavily_penalised_lambdas() -> None:
    medians = dict(zip(GPC_LAMBDAS, [0.1, 5.0, 4.0, 2.0, 2.0, 3.0, 9.0], strict=True))
    frames = {gpc_key("fig4", lam): _frame(3, iae_post=[m] * 3) for lam, m in medians.items()}
    # Table 1's λ (the lowest median here) is not a heavy penalty; 0.1 and 1 tie: the first
    assert gpc_fails_on_hammerstein.best_lambda(frames, "fig4") == 0.1
    frames[gpc_key("fig4", 1e-3)] = _frame(3, iae_post=[1.0] * 3)
    assert (
        gpc_fails_on_hammerstein.best_lambda(frames, "fig4") == 1e-3
    )  # the smallest heavy λ is a candidate too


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
    assert gpc_fails_on_hammerstein.best_lambda_of_summary(summary, "model2") == 1e-3
    assert gpc_fails_on_hammerstein.best_lambda_of_summary(summary, "model3") == 0.1
    with pytest.raises(KeyError, match="model4: no GPC λ sweep"):
        gpc_fails_on_hammerstein.best_lambda_of_summary(summary, "model4")


def test_tuning_label_names_each_setting_by_its_last_part() -> None:
    key = RunKey("fig4", (("controller.lam", 1.0), ("controller.orders", "plant"), ("x.N2", 6)))
    assert gpc_fails_on_hammerstein.tuning_label(key) == "lam=1, orders=plant, N2=6"
    deep = RunKey("fig4", (("controller.model.nA", 3), ("a.b.c", 0.5)))
    assert gpc_fails_on_hammerstein.tuning_label(deep) == "nA=3, c=0.5"
    assert (
        gpc_fails_on_hammerstein.tuning_label(RunKey("fig4", (("estimator.forgetting", 0.98),)))
        == "forgetting=0.98"
    )


# ---------------------------------------------------------------- small pieces
def test_median_and_the_unstable_note() -> None:
    assert common.med([3.0, 1.0, 2.0, 10.0]) == 2.5
    assert common.g(0.123456) == "0.123"
    df = _frame(unstable=[0, 1, 0, 1], unstable_at=[-1, 3, -1, 7])
    assert common.stable(df).tolist() == [True, False, True, False]
    assert common.unstable_note(df) == "2 unstable, at samples [3, 7]"
    assert common.unstable_note(_frame()) == "0 unstable"


def test_seeds_locked_on_an_input_bound_are_named() -> None:
    df = _frame(status=["ok", "saturated", "unstable", "saturated"], unstable=[0, 0, 1, 0])
    note = "; 2 saturated (seeds [1, 3]: the input locked on a bound)"
    assert common.saturated_note(df) == note
    assert common.unstable_note(df) == "1 unstable, at samples [-1]" + note
    assert common.saturated_note(_frame()) == ""  # none saturated
    assert common.saturated_note(_frame().drop(columns="status")) == ""  # no status recorded


def test_deterministic_only_when_every_run_behind_a_row_is() -> None:
    det, noisy = _frame(deterministic=[True] * N), _frame()
    mixed = _frame(deterministic=[True, True, False, True])
    assert common.all_deterministic(det) is True and common.all_deterministic(det, det) is True
    assert (
        common.all_deterministic(noisy) is False
        and common.all_deterministic(det, noisy) is False
        and common.all_deterministic(mixed) is False
    )
    assert (
        common.all_deterministic(_frame(deterministic=[1, 1, 1, 1])) is True
    )  # stored as 0/1 in a CSV


def test_cols_keeps_the_per_seed_columns_in_order() -> None:
    df = _frame().assign(other=1.0)
    out = common.cols(df.iloc[::-1], ("lam",))
    assert list(out.columns) == [*common.PER_SEED, "lam"]
    assert "status" in common.PER_SEED and "segs" not in out.columns
    assert list(out.index) == list(range(N)) and out["seed"].tolist() == [3, 2, 1, 0]


def test_a_value_that_differs_within_a_configuration_is_refused() -> None:
    assert common.constant(_frame(), "t_post") == 50.0
    df = _frame(orders=["(2, 1)", "(2, 1)", "(1, 1)", "(2, 1)"])
    with pytest.raises(RuntimeError, match=r"^orders: one value per configuration expected"):
        common.constant(df, "orders")
    many = _frame(t_post=[50.0, 51.0, 52.0, 53.0])
    with pytest.raises(RuntimeError, match=r"expected, got 50\.0, 51\.0, 52\.0$"):
        common.constant(many, "t_post")  # the first three values named


def test_the_judge_reads_its_window_and_threshold() -> None:
    df = _frame(
        offset_post=[0.01, 0.02, 0.03, 0.04],
        mean_offset_post=[-0.01, 0.0, 0.01, 0.02],
        segs=_segs([-0.06, 0.02, -0.08, 0.075]),
    )
    np.testing.assert_array_equal(J.offsets(df), [0.01, 0.02, 0.03, 0.04])  # stored metric
    np.testing.assert_array_equal(J.means(df), [-0.01, 0.0, 0.01, 0.02])
    np.testing.assert_allclose(J5.offsets(df), [0.06, 0.02, 0.08, 0.075])  # the segments
    np.testing.assert_allclose(J5.means(df), [-0.06, 0.02, -0.08, 0.075])
    assert (J.tau(df), J5.tau(df)) == (0.05, 0.07)
    assert (J.tau(df, paper_noise=True), J5.tau(df, paper_noise=True)) == (0.03, 0.035)
    assert JC.tau(df) == pytest.approx(0.02)  # the closed-loop figure scaled to this plant
    assert JC.tau(df.assign(tau_band=1.0)) == 0.05  # the CSTR's band: the same either way


def test_offset_and_sign_evidence() -> None:
    df = _frame(
        unstable=[0, 0, 1, 0],
        unstable_at=[-1, -1, 9, -1],
        offset_post=[0.01, 0.06, math.inf, 0.05],
        iae_post=[1.0, 2.0, math.inf, 3.0],
        max_abs_u=[1.0, 2.0, 100.0, 4.0],
        mean_offset_post=[-0.1, 0.2, -0.3, 0.0],
        x_clips=[3, 5, 7, 2],
        tau_offset=[0.5] * N,  # the stored run threshold is not what the claims judge with
    )
    off = common.offset_evidence(df, J)
    assert off.limit == off.threshold_value == 0.05
    assert off.facts == {
        "unstable_note": "1 unstable, at samples [9]",
        "median_iae_post": 2.5,
        "median_max_abs_u": 3.0,
    }
    assert off.deterministic is False
    r = build_row(row("C2a"), off)
    assert (r["n"], r["n_pass"]) == (4, 2)  # stable and <= τ: 0.01 and 0.05
    sign = common.sign_evidence(df, J)
    np.testing.assert_array_equal(sign.values, [-0.1, 0.2, 0.0])  # stable seeds only
    assert list(sign.stable) == [True] * 3
    # negative seeds with an x clip: −0.1 (3 clips); +0.2 is positive and 0.0 is neither
    assert sign.facts == {
        "n_x_clipped": 1,
        "median_x_clips": 3.0,
        "n_positive": 1,
        "n_runs": 4,
        "n_unstable": 1,
    }
    assert sign.deterministic is False
    r = build_row(row("C2f"), sign)
    assert (r["n"], r["n_pass"]) == (3, 1)
    # a fact of the caller's (GPC's tuning) is passed through; deterministic runs marked
    det = df.assign(deterministic=True)
    gpc = common.sign_evidence(det, J, tuning="lam=1")
    assert gpc.facts["tuning"] == "lam=1" and gpc.deterministic is True
    assert common.offset_evidence(det, J).deterministic is True
    # another window: the segments' offsets and that window's threshold
    five = df.assign(segs=_segs([0.06, -0.02, 0.0, -0.075]))
    off5 = common.offset_evidence(five, J5)
    np.testing.assert_allclose(off5.values, [0.06, 0.02, math.inf, 0.075])
    assert off5.limit == off5.threshold_value == 0.07
    sign5 = common.sign_evidence(five, J5)
    np.testing.assert_allclose(sign5.values, [0.06, -0.02, -0.075])
    assert (sign5.facts["n_positive"], sign5.facts["n_x_clipped"]) == (1, 2)
    assert common.offset_evidence(df, JC).limit == pytest.approx(0.02)


# ---------------------------------------------------------------- C1
def _c1_frames(
    ratios: list[float], act: list[float], deterministic: tuple[bool, ...] = (False,) * 4
) -> dict[RunKey, pd.DataFrame]:
    """NLGPC / GPC ratios ``ratios`` (IAE_post) and ``act`` (input activity at the changes);
    GPC's metrics are 2 everywhere, NLGPC's activity between the changes half of GPC's
    (none at all on the last seed). ``deterministic``: of fig1, fig2 and their noise-free
    runs."""
    n = len(ratios)
    two = np.full(n, 2.0)
    between = np.ones(n)
    between[-1] = 0.0
    d1, d2, d1nf, d2nf = deterministic
    return {
        RunKey("fig1"): _frame(
            n,
            iae_post=2 * np.array(ratios),
            iae=8 * np.array(ratios),
            act_change=2 * np.array(act),
            act_between=between,
            tv_u=3 * two,
            offset_post=np.arange(n) / 100,
            status=["ok"] * (n - 1) + ["saturated"],
            deterministic=[d1] * n,
        ),
        RunKey("fig2"): _frame(
            n,
            iae_post=two,
            iae=2 * two,
            act_change=two,
            act_between=two,
            tv_u=two,
            status=["saturated"] + ["ok"] * (n - 1),
            deterministic=[d2] * n,
        ),
        RunKey("fig1", (NOISE_FREE,)): _frame(1, iae_post=[2.6], deterministic=[d1nf]),
        RunKey("fig2", (NOISE_FREE,)): _frame(1, iae_post=[2.0], deterministic=[d2nf]),
    }


def test_c1_similar_means_within_a_factor_of_1_25_either_way() -> None:
    """'Similar' (method §11, the claims table): a ratio in [1/1.25, 1.25], ends included."""
    assert SIMILAR_FACTOR == 1.25  # the band docs/method.md and REPORT.md state
    ratios = [1.25, 0.8, 1.24, 0.81, 1.26, 0.79]
    act = [1.01, 1.0, 0.99, 2.0, 3.0, 0.0]
    evidence, sweeps = similar_on_linear.c1(_c1_frames(ratios, act), J)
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
        # NLGPC's saturated seeds are named (GPC's first seed is not NLGPC's business)
        "saturated_note": "; NLGPC: 1 saturated (seeds [5]: the input locked on a bound)",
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
    assert evidence["C1c"].facts == {
        "band_lo": 0.8,
        "band_hi": 1.25,
        "median_ratio_noisy": pytest.approx(1.025),
    }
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
        "status_nlgpc",
        "status_gpc",
    ]
    np.testing.assert_allclose(sweep["iae_post_ratio"], ratios)
    np.testing.assert_allclose(sweep["act_change_ratio"], act)
    np.testing.assert_allclose(sweep["act_between_ratio"], [0.5] * 5 + [0.0])
    np.testing.assert_allclose(sweep["tv_u_ratio"], 3.0)
    np.testing.assert_allclose(sweep["iae_nlgpc"], 8 * np.array(ratios))
    np.testing.assert_allclose(sweep["offset_post_nlgpc"], np.arange(6) / 100)
    assert sweep["offset_post_gpc"].eq(0.02).all() and sweep["iae_gpc"].eq(4.0).all()
    assert sweep["seed"].tolist() == list(range(6))
    assert sweep["status_nlgpc"].tolist() == ["ok"] * 5 + ["saturated"]
    assert sweep["status_gpc"].tolist() == ["saturated"] + ["ok"] * 5
    # no NLGPC seed saturated: no note
    quiet = _c1_frames(ratios, act)
    quiet[RunKey("fig1")] = quiet[RunKey("fig1")].assign(status="ok")
    assert similar_on_linear.c1(quiet, J)[0]["C1a"].facts["saturated_note"] == ""
    assert (
        "saturated" not in build_row(row("C1a"), similar_on_linear.c1(quiet, J)[0]["C1a"])["reason"]
    )


def test_c1_rows_are_deterministic_only_when_both_controllers_runs_are() -> None:
    ratios, act = [1.0, 1.1], [2.0, 0.0]
    rows = ("C1a", "C1b", "C1d")
    noisy = similar_on_linear.c1(_c1_frames(ratios, act), J)[0]
    assert not any(noisy[r].deterministic for r in (*rows, "C1c"))
    det = similar_on_linear.c1(_c1_frames(ratios, act, (True, True, True, True)), J)[0]
    assert all(det[r].deterministic for r in (*rows, "C1c"))
    # the noisy pair and the noise-free pair are judged apart
    nf_only = similar_on_linear.c1(_c1_frames(ratios, act, (False, True, True, True)), J)[0]
    assert not any(nf_only[r].deterministic for r in rows) and nf_only["C1c"].deterministic
    one_nf = similar_on_linear.c1(_c1_frames(ratios, act, (True, True, True, False)), J)[0]
    assert all(one_nf[r].deterministic for r in rows) and not one_nf["C1c"].deterministic
    built = _rows(det)
    assert built["C1a"]["deterministic"] and math.isnan(built["C1a"]["ci_low"])


def test_c1_needs_paired_seeds() -> None:
    frames = _c1_frames([1.0, 1.0], [1.0, 1.0])
    frames[RunKey("fig2")] = _frame(2, seed=[0, 5])
    with pytest.raises(RuntimeError, match=r"^C1: NLGPC and GPC runs are not paired by seed$"):
        similar_on_linear.c1(frames, J)


# ---------------------------------------------------------------- C2 (C3 alike)
BEST = next(iter(GPC_VARIANTS))  # the best-tuned GPC of _c2_frames: λ = 0.1 and this variant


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
    frames[gpc_key("fig4", 0.1, BEST)] = _frame(
        iae_post=[5.0] * N,
        offset_post=[0.1, 0.01, 0.2, 0.06],
        unstable=[0, 0, 1, 0],
        mean_offset_post=[0.05, -0.01, 0.1, 0.02],
    )
    for key, df in frames.items():  # the tuning columns the records carry
        if key.get("controller.lam") is not None:
            frames[key] = df.assign(
                lam=key.get("controller.lam"),
                forgetting=key.get("estimator.forgetting", 1.0),
                orders=key.get("controller.orders", "selected"),
            )
    mkey = map_best_key("C2", map_best_settings(["C2"])["C2"])
    frames[mkey] = _frame(
        iae_post=[8.0, 20.0, 7.0, 9.0], unstable=[0, 1, 0, 0], offset_post=[0.04, 0.3, 0.06, 0.07]
    )
    # the persistence runs of the best-tuned GPC and the map's (long segments, noise-free)
    for key in (gpc_key("fig4", 0.1, BEST), mkey):
        frames.update(_persist_frames(key))
    return frames


def _persist_frames(key: RunKey) -> dict[RunKey, pd.DataFrame]:
    """GPC run ``key``'s persistence runs: long segments noisy, and noise-free long, short."""
    return {
        persist_key(key): _frame(offset_post=[0.06, 0.01, 0.02, 0.03]),
        persist_key(key, noise_free=True): _frame(n=1, offset_post=[0.002], deterministic=[True]),
        persist_key(key, noise_free=True, long=False): _frame(
            n=1, offset_post=[0.04], deterministic=[True]
        ),
    }


def test_c2_rows_from_hand_made_runs() -> None:
    frames = _c2_frames()
    evidence, sweeps = gpc_fails_on_hammerstein.c23("C2", frames, J)
    rows = _rows(evidence)
    n_pass = {rid: r["n_pass"] for rid, r in rows.items()}
    assert n_pass == {
        "C2a": 3,  # stable with offset <= 0.05
        "C2b": 3,  # one unstable, excursions above one range 1.01 and 3; 0.99 below
        "C2c": 2,  # λ = 0.1 stable and below the loose run's IAE: 8 < inf, 9 < 10
        "C2d": 2,  # IAE ratio to NLGPC 8/4 = 2 and 8.9/7 = 1.27 above 1.25; 1.2, 1 not
        "C2e": 2,  # the best-tuned GPC (a variant): stable and offset > 0.05: 0.1, 0.06
        "C2f": 3,  # NLGPC's negative mean offsets
        "C2g": 1,  # the best-tuned GPC's negative mean offsets, stable seeds: −0.01
        "C2d-map": 3,  # ratios 2, 2 (an unstable seed counts too), 1.29 above 1.25; 0.78 not
        "C2e-map": 2,  # stable seeds with offset > 0.05: 0.06, 0.07
        "C2e-persists": 1,  # long segments: 0.06 > 0.05; 0.01, 0.02, 0.03 not
        "C2e-persists-nf": 0,  # noise-free 0.002 below the 1 % floor 0.01
        "C2e-map-persists": 1,
        "C2e-map-persists-nf": 0,
    }
    assert rows["C2e-persists-nf"]["threshold_value"] == pytest.approx(0.01)
    assert rows["C2e-persists"]["threshold_value"] == 0.05
    assert "0.04 at 50-sample segments and 0.002 at 400" in rows["C2e-persists"]["reason"]
    assert rows["C2e-persists-nf"]["detectable"] == pytest.approx(0.01)  # no noise: the floor
    assert rows["C2b"]["threshold"] == "unstable or > 1"
    assert math.isnan(rows["C2c"]["threshold_value"])  # a per-seed limit: no one number
    np.testing.assert_array_equal(evidence["C2c"].limit, [math.inf, 10.0, 10.0, 10.0])
    # NLGPC's and GPC's offset rows: the same threshold (this plant's, from each frame)
    assert rows["C2a"]["threshold_value"] == rows["C2e"]["threshold_value"] == 0.05
    assert rows["C2e-map"]["threshold_value"] == 0.05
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
    assert facts["C2c"] == {
        "lam": 0.1,
        "lam_loose": GPC_LAMBDAS[0],
        "n_stable": 3,
        "n_loose_unstable": 1,
        # where the loose loop is stable (seeds 1-3): λ = 0.1 stable and below 10 in seed 2
        # only (12 is not below 10, seed 3 unstable)
        "loose_stable_note": "where it is stable, 1 of 3 seeds are better",
    }
    assert "unstable in 1 of 4 seeds" in rows["C2c"]["reason"]
    assert facts["C2d"] == {"lam": 0.1, "median_iae_post_gpc": 8.95, "median_iae_post": 8.0}
    assert evidence["C2d"].stable.all() and evidence["C2d-map"].stable.all()  # paired: all
    assert facts["C2e"] == {
        "best_tuning": "lam=0.1, forgetting=0.98",
        "n_grid": len(GPC_LAMBDAS) + len(GPC_VARIANTS),
        "larger_lambda_offsets": "λ = 1: 0.11, λ = 10: 0.12, λ = 100: 0.13",
        "median_offset_nlgpc": 0.025,
        "median_mean_offset": 0.035,
    }
    assert facts["C2f"] == {
        "n_x_clipped": 2,
        "median_x_clips": 1.5,
        "n_positive": 1,
        "n_runs": 4,
        "n_unstable": 0,
    }
    # the GPC sign test: the best-tuned GPC's stable seeds (not the loose or best-λ runs)
    np.testing.assert_array_equal(evidence["C2g"].values, [0.05, -0.01, 0.02])
    assert facts["C2g"] == {
        "n_x_clipped": 0,
        "median_x_clips": 0.0,
        "n_positive": 2,
        "n_runs": 4,
        "n_unstable": 1,
        "tuning": "lam=0.1, forgetting=0.98",
    }
    assert rows["C2g"]["reason"] == (
        "1 of 3 stable seeds have y above w on average, 2 below (sign test p = 1); GPC at "
        "lam=0.1, forgetting=0.98."
    )
    map_tuning = "lam=1, N2=3, Nu=1, T=[1,-0.8], orders=selected, forgetting=0.98"
    assert facts["C2d-map"] == {
        "map_tuning": map_tuning,
        "n_unstable_gpc": 1,
        "median_iae_post_gpc": 8.5,
        "median_iae_post": 8.0,
    }
    assert facts["C2e-map"] == {
        "map_tuning": map_tuning,
        "n_unstable_gpc": 1,
        "median_offset_nlgpc": 0.025,
        "median_mean_offset": -0.01,
    }
    per_seed = sweeps["c2_model2"]
    assert per_seed.groupby("tuning", sort=False).size().to_dict() == {
        "Table 1": N,
        "lam=0.0001": N,
        "lam=0.1 (best λ)": N,
        "lam=0.1, forgetting=0.98 (best tuned)": N,
        f"{map_tuning} (tuning map)": N,
        "lam=0.1, forgetting=0.98 (best tuned, period=400)": N,
    }
    assert per_seed["controller"].tolist() == ["nlgpc"] * N + ["gpc"] * 5 * N
    assert per_seed.index.equals(pd.RangeIndex(6 * N))


def test_c2_without_unstable_loose_runs_says_so() -> None:
    frames = _c2_frames()
    frames[gpc_key("fig4", GPC_LAMBDAS[0])] = _frame(excursion_post=[0.5, 2.0, 0.5, 0.5])
    evidence, _ = gpc_fails_on_hammerstein.c23("C2", frames, J)
    assert evidence["C2b"].facts["median_unstable_at"] == "-"
    assert evidence["C2e"].facts["best_tuning"] == "lam=0.1, forgetting=0.98"
    frames[gpc_key("fig4", 100.0)] = _frame(iae_post=[1.0] * N)  # now the best λ is the largest
    frames.update({gpc_key("fig4", 100.0, v): _frame() for v in GPC_VARIANTS})
    frames.update(_persist_frames(gpc_key("fig4", 100.0)))
    evidence, _ = gpc_fails_on_hammerstein.c23("C2", frames, J)
    assert evidence["C2e"].facts["larger_lambda_offsets"] == "no larger λ"


def _c2_window5_frames() -> dict[RunKey, pd.DataFrame]:
    """:func:`_c2_frames` with 5-sample segment offsets that tell another story."""
    frames = _c2_frames()

    def seg(key: RunKey, w5: list[float]) -> None:
        frames[key] = frames[key].assign(segs=_segs(w5))

    seg(RunKey("fig3"), [-0.06, 0.02, -0.08, 0.075])
    seg(gpc_key("fig4", 0.1, BEST), [0.09, -0.08, 0.5, 0.075])  # seed 2 unstable
    seg(
        map_best_key("C2", map_best_settings(["C2"])["C2"]), [0.08, 0.5, 0.075, 0.072]
    )  # seed 1 unstable
    for lam, o in ((1.0, 0.21), (10.0, 0.22), (100.0, 0.23)):
        seg(gpc_key("fig4", lam), [o] * N)
    return frames


def test_c2_another_window_judges_both_controllers_with_it() -> None:
    """X2: NLGPC's offset and sign rows and GPC's alike read the 5-sample offsets and are
    held to the 5-sample threshold; the IAE rows do not depend on the window."""
    frames = _c2_window5_frames()
    evidence, _ = gpc_fails_on_hammerstein.c23("C2", frames, J5)
    rows = _rows(evidence)
    default = _rows(gpc_fails_on_hammerstein.c23("C2", frames, J)[0])
    assert {rid: r["n_pass"] for rid, r in rows.items()} == {
        "C2a": 2,  # |−0.06|, 0.02 <= 0.07; 0.08 and 0.075 not
        "C2b": default["C2b"]["n_pass"],
        "C2c": default["C2c"]["n_pass"],
        "C2d": default["C2d"]["n_pass"],
        "C2e": 3,  # stable and > 0.07: 0.09, |−0.08|, 0.075
        "C2f": 2,  # NLGPC's negative 5-sample offsets
        "C2g": 1,  # the best-tuned GPC's: −0.08 of 0.09, −0.08, 0.075
        "C2d-map": default["C2d-map"]["n_pass"],
        "C2e-map": 3,  # 0.08, 0.075, 0.072 (seed 1 unstable)
        # the persistence runs have no stored 5-sample segment: inf, above any threshold
        "C2e-persists": 4,
        "C2e-persists-nf": 1,
        "C2e-map-persists": 4,
        "C2e-map-persists-nf": 1,
    }
    for rid in ("C2a", "C2e", "C2e-map"):
        assert rows[rid]["threshold_value"] == 0.07, rid
    f = {rid: e.facts for rid, e in evidence.items()}
    assert f["C2e"]["median_offset_nlgpc"] == pytest.approx(0.0675)  # NLGPC's, 5 samples
    assert f["C2e"]["median_mean_offset"] == pytest.approx(0.075)  # unstable seed: no mean
    assert f["C2e"]["larger_lambda_offsets"] == "λ = 1: 0.21, λ = 10: 0.22, λ = 100: 0.23"
    assert f["C2e-map"]["median_mean_offset"] == pytest.approx(0.075)
    assert f["C2e-map"]["median_offset_nlgpc"] == pytest.approx(0.0675)
    assert (f["C2f"]["n_positive"], f["C2g"]["n_positive"]) == (2, 2)
    np.testing.assert_allclose(evidence["C2g"].values, [0.09, -0.08, 0.075])


def test_c2_closed_loop_threshold_is_the_same_for_both_controllers() -> None:
    """X1 closed_loop: τ = 0.04 · 0.05 / 0.1 = 0.02 for NLGPC's row and GPC's."""
    evidence, _ = gpc_fails_on_hammerstein.c23("C2", _c2_frames(), JC)
    rows = _rows(evidence)
    for rid in ("C2a", "C2e", "C2e-map"):
        assert rows[rid]["threshold_value"] == pytest.approx(0.02), rid
    assert (rows["C2a"]["n_pass"], rows["C2e"]["n_pass"], rows["C2e-map"]["n_pass"]) == (2, 2, 3)


def test_c2_gpc_sign_test_without_a_stable_seed_is_not_testable() -> None:
    frames = _c2_frames()
    frames[gpc_key("fig4", 0.1, BEST)] = frames[gpc_key("fig4", 0.1, BEST)].assign(unstable=1)
    r = build_row(row("C2g"), gpc_fails_on_hammerstein.c23("C2", frames, J)[0]["C2g"])
    assert (r["n"], r["verdict"]) == (0, NOT_TESTABLE)
    assert r["reason"] == (
        "Not testable: no stable seed whose offset has a sign (4 of 4 runs unstable)."
    )


def test_c2_rows_are_deterministic_when_their_runs_are() -> None:
    det = {k: df.assign(deterministic=True) for k, df in _c2_frames().items()}
    evidence = gpc_fails_on_hammerstein.c23("C2", det, J)[0]
    assert all(e.deterministic for e in evidence.values())
    noisy = gpc_fails_on_hammerstein.c23("C2", _c2_frames(), J)[
        0
    ]  # the -nf rows' runs are noise-free
    assert {r for r, e in noisy.items() if e.deterministic} == {
        "C2e-persists-nf",
        "C2e-map-persists-nf",
    }
    # a noisy NLGPC: every row that judges NLGPC's runs; a noisy loose GPC: C2b and C2c
    nl = gpc_fails_on_hammerstein.c23(
        "C2", {**det, RunKey("fig3"): _c2_frames()[RunKey("fig3")]}, J
    )[0]
    assert {r for r, e in nl.items() if not e.deterministic} == {"C2a", "C2d", "C2f", "C2d-map"}
    lk = gpc_key("fig4", GPC_LAMBDAS[0])
    loose = gpc_fails_on_hammerstein.c23("C2", {**det, lk: _c2_frames()[lk]}, J)[0]
    assert {r for r, e in loose.items() if not e.deterministic} == {"C2b", "C2c"}
    heavy_key = gpc_key("fig4", 0.1)
    heavy = gpc_fails_on_hammerstein.c23("C2", {**det, heavy_key: _c2_frames()[heavy_key]}, J)[0]
    assert {r for r, e in heavy.items() if not e.deterministic} == {"C2c", "C2d"}


def test_gpc_sweep_summarises_every_lambda_run() -> None:
    frames = dict(reversed(_c2_frames().items()))  # the summary is sorted, whatever the order
    frames[RunKey("fig4", (("controller.lam", 1.0),), "map")] = _frame()  # a group: left out
    frames[RunKey("fig4")] = _frame()  # no λ setting: left out
    out = gpc_fails_on_hammerstein.gpc_sweep(frames, ["C2"])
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
    assert gpc_fails_on_hammerstein.gpc_sweep(frames, ["C1"]) == {}
    # a later claim alone: the sweep of its plant only
    m4 = {gpc_key("model4_gpc", lam): _frame(lam=lam) for lam in GPC_LAMBDAS}
    out4 = gpc_fails_on_hammerstein.gpc_sweep({**frames, **m4}, ["C4"])
    assert set(out4["gpc_lambda"]["plant"]) == {"model4"}
    assert len(out4["gpc_tuning_summary"]) == len(GPC_LAMBDAS)


# ---------------------------------------------------------------- C4, C5, C7
def _c4_frames(n: int = N, n_pass: int = 3) -> dict[RunKey, pd.DataFrame]:
    """NLGPC on model 4 with ``n_pass`` of ``n`` offsets within 0.05; GPC best at λ = 1."""
    offsets = [0.01] * n_pass + [0.5] * (n - n_pass)
    frames = {RunKey("fig7"): _frame(n, offset_post=offsets)}
    meds = dict(zip(GPC_LAMBDAS, [9.0, 8.0, 7.0, 6.0, 5.0, 6.0, 7.0], strict=True))
    for lam, m in meds.items():
        frames[gpc_key("model4_gpc", lam)] = _frame(n, iae_post=[m] * n, lam=[lam] * n)
    frames[gpc_key("model4_gpc", GPC_LAMBDAS[0])] = _frame(
        n, unstable=[1] * (n - 1) + [0], lam=[GPC_LAMBDAS[0]] * n
    )
    frames[gpc_key("model4_gpc", 1.0)] = _frame(
        n,
        iae_post=[5.0] * n,
        unstable=[0, 1] + [0] * (n - 2),
        mean_offset_post=[-0.02, 0.5, 0.03] + [-0.01] * (n - 3),
        lam=[1.0] * n,
    )
    return frames


def test_c4_rows() -> None:
    frames = _c4_frames()
    evidence, sweeps = good_on_bilinear.c4(frames, J)
    rows = _rows(evidence)
    assert rows["C4a"]["n_pass"] == 3 and rows["C4b"]["n_pass"] == 4
    f = evidence["C4a"].facts
    assert (f["n_unstable_gpc"], f["n_gpc"], f["lam_gpc"], f["n_stable_gpc_best"]) == (3, N, 1.0, 3)
    assert f["median_iae_post_gpc_best"] == 5.0
    # C4c: the sign test of GPC at its best λ (not at Table 1's), stable seeds
    np.testing.assert_array_equal(evidence["C4c"].values, [-0.02, 0.03, -0.01])
    assert evidence["C4c"].facts["tuning"] == "lam=1"
    assert evidence["C4c"].facts["n_positive"] == 1
    assert (rows["C4c"]["n"], rows["C4c"]["n_pass"]) == (3, 2)
    assert rows["C4c"]["statement"].endswith("(lam=1)")
    assert sweeps["c4_model4"]["controller"].tolist() == ["nlgpc"] * N + ["gpc"] * N
    assert sweeps["c4_model4"].index.equals(pd.RangeIndex(2 * N))
    # another window: the sign rows of both controllers read the 5-sample offsets
    five = {**frames}
    five[RunKey("fig7")] = frames[RunKey("fig7")].assign(segs=_segs([0.1, 0.2, -0.3, 0.4]))
    best = gpc_key("model4_gpc", 1.0)
    five[best] = frames[best].assign(segs=_segs([0.1, 9.0, 0.2, 0.3]))
    e5 = good_on_bilinear.c4(five, J5)[0]
    assert e5["C4b"].facts["n_positive"] == 3 and e5["C4c"].facts["n_positive"] == 3
    np.testing.assert_allclose(e5["C4a"].values, [0.1, 0.2, 0.3, 0.4])
    assert e5["C4a"].limit == 0.07


def _c5_frames() -> dict[RunKey, pd.DataFrame]:
    frames: dict[RunKey, pd.DataFrame] = {}
    for i, case in enumerate(MISMATCH_CASES):
        frames[mismatch_key(case)] = _frame(
            unstable=[0, 0, 0, int(i == 0)],
            offset_post=[0.01, 0.04, 0.06, 0.5],
            x_clips=[0, 2, 4, 6],
            segs=_segs([0.01, 0.065, 0.08, 0.5]),
        )
        nf = math.inf if i == 1 else 0.001 * (i + 1)
        frames[mismatch_key(case, noise_free=True)] = _frame(
            1, offset_post=[nf], segs=_segs([0.002 * (i + 1)]), deterministic=[True]
        )
    for lam in NLGPC_LAMBDAS:
        frames[lambda_key(lam)] = _frame(
            1,
            offset_post=[lam / 10],
            lambda_bias_pred=[lam / 9],
            segs=_segs([lam / 5]),
            deterministic=[True],
        )
    frames[lambda_key(1.0)] = frames[lambda_key(1.0)].assign(unstable=1)
    return frames


def test_c5_rows() -> None:
    frames = _c5_frames()
    evidence, sweeps = no_steady_state_error.c5(frames, J, disturbances=False)
    assert not any(rid.startswith("C5-") for rid in evidence)
    rows = _rows(evidence)
    assert (rows["C5a"]["n"], rows["C5a"]["n_pass"]) == (4, 2)  # the unstable seed fails
    assert (rows["C5b"]["n"], rows["C5b"]["n_pass"]) == (4, 2)
    assert list(evidence["C5a"].stable) == [True, True, True, False]  # every seed, judged
    assert evidence["C5a"].limit == evidence["C5a"].threshold_value == 0.05
    fa, fb = evidence["C5a"].facts, evidence["C5b"].facts
    assert fa["case_text"] == next(iter(MISMATCH_CASES.values()))[0]
    assert (fa["n_unstable"], fa["n_stable"], fa["median_x_clips"]) == (1, 3, 3.0)
    assert fa["n_stable_within"] == 2 and fa["premise"] == ""
    assert fa["noise_free_offset"] == "offset 0.001" and fb["noise_free_offset"] == "unstable"
    assert not evidence["C5a"].deterministic  # the noisy runs judge the row
    lam_ev = evidence["C5λ"]
    assert lam_ev.limit == lam_ev.threshold_value == 0.03  # model 1's τ at the paper's noise
    assert rows["C5λ"]["n_pass"] == 4  # 1e-5 … 0.01 below 0.03, 0.1 not
    assert lam_ev.facts["measured"] == "1e-05, 0.0001, 0.001, 0.01, 0.1"
    assert lam_ev.facts["predicted"].startswith("1.11e-05, 0.000111")
    assert lam_ev.facts["monotone"] == "growing"
    assert lam_ev.facts["lambdas"] == list(NLGPC_LAMBDAS)
    assert list(lam_ev.stable) == [True] * 4 + [False]
    assert lam_ev.deterministic and math.isnan(rows["C5λ"]["ci_low"])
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
    c5 = no_steady_state_error.c5(frames, J, disturbances=False)[0]
    assert c5["C5λ"].facts["monotone"] == "not monotone"
    assert not c5["C5λ"].deterministic  # one λ's run is noisy
    det = {k: df.assign(deterministic=True) for k, df in _c5_frames().items()}
    assert no_steady_state_error.c5(det, J, disturbances=False)[0]["C5a"].deterministic


def test_c5_with_another_window_and_threshold() -> None:
    evidence, _ = no_steady_state_error.c5(_c5_frames(), J5, disturbances=False)
    rows = _rows(evidence)
    np.testing.assert_allclose(evidence["C5a"].values, [0.01, 0.065, 0.08, np.inf])  # inf: unstable
    assert evidence["C5a"].limit == 0.07 and rows["C5a"]["n_pass"] == 2
    assert evidence["C5b"].facts["noise_free_offset"] == "offset 0.004"  # its 5-sample offset
    lam_ev = evidence["C5λ"]
    assert lam_ev.limit == 0.035  # the paper's noise, 5 samples
    np.testing.assert_allclose(lam_ev.values[:4], np.array(NLGPC_LAMBDAS[:4]) / 5)
    assert lam_ev.values[4] == math.inf  # the unstable λ
    closed = no_steady_state_error.c5(_c5_frames(), JC, disturbances=False)[0]
    assert closed["C5a"].limit == pytest.approx(0.02)
    assert closed["C5λ"].limit == pytest.approx(0.04 * 0.03 / 0.1)  # τ at the paper's noise


def test_c5_without_a_stable_seed_is_a_finding_not_untestable() -> None:
    """Every run unstable: n counts them, the claim of no steady-state error fails (no run
    reaches a steady state), and the reason says the premise fails in every run."""
    frames = _c5_frames()
    first = mismatch_key(next(iter(MISMATCH_CASES)))
    frames[first] = frames[first].assign(unstable=1, offset_post=np.inf)
    e = no_steady_state_error.c5(frames, J, disturbances=False)[0]["C5a"]
    assert e.facts["n_unstable"] == N and e.facts["n_stable"] == 0
    assert e.noise is None  # no stable run: no offset whose size a power could be of
    r = build_row(row("C5a"), e)
    assert (r["n"], r["n_pass"], r["verdict"]) == (N, 0, "not reproduced")
    assert (
        f"0/{N} seeds stable and within it ({N} of {N} unstable: the premise of the paper's "
        "argument, a stable loop, fails in every run"
    ) in r["reason"]
    assert r["reason"].endswith("Noise-free the same mismatch: offset 0.001 (median 3 x clips).")
    assert math.isnan(r["detectable"])


def _disturbance_evidence_stub() -> dict[str, Evidence]:
    facts = {
        "after": 150,
        "beyond_floor": "",
        "floor_note": "",
        "n_left_out": 0,
        "median_raw": 0.01,
        "other": "GPC",
        "median_other": 0.02,
    }
    rids = [r.id for r in ROWS if r.id.startswith("C5-")]
    return {rid: Evidence([0.01], [True], 0.05, 0.05, dict(facts)) for rid in rids}


def test_c5_adds_the_disturbance_rows_judged_with_the_same_analysis(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    seen: list[tuple[Any, ...]] = []
    stub = _disturbance_evidence_stub()

    def disturbance_evidence(frames: Any, analysis: Analysis, taus: Taus) -> Any:
        seen.append((frames, analysis, taus))
        return stub

    monkeypatch.setattr(disturbance_claims, "disturbance_evidence", disturbance_evidence)
    frames = _c5_frames()
    evidence, _ = no_steady_state_error.c5(frames, J5)  # with the disturbance rows by default
    assert len(seen) == 1 and seen[0][0] is frames
    assert seen[0][1] is J5.analysis and seen[0][2] is J5.taus
    assert all(evidence[rid] is e for rid, e in stub.items())
    assert "C5a" in evidence and "C5λ" in evidence
    no_steady_state_error.c5(frames, J5, disturbances=False)
    assert len(seen) == 1  # not asked for


def test_a_case_without_a_row_letter_is_an_error(monkeypatch: pytest.MonkeyPatch) -> None:
    """Five rows C5a–e and C7a–e: a sixth case fails loudly instead of being dropped."""
    extra = {**MISMATCH_CASES, "sixth": MISMATCH_CASES["model2_first_order_A"]}
    monkeypatch.setattr(no_steady_state_error, "MISMATCH_CASES", extra)
    frames = {mismatch_key(c): _frame() for c in MISMATCH_CASES}
    frames.update({mismatch_key(c, noise_free=True): _frame(1) for c in MISMATCH_CASES})
    frames.update({lambda_key(lam): _frame(1) for lam in NLGPC_LAMBDAS})
    with pytest.raises(ValueError, match="zip"):
        no_steady_state_error.c5(frames, J, disturbances=False)
    plants = {**NEW_PLANTS, "sixth": NEW_PLANTS["high_nB"]}
    monkeypatch.setattr(not_restricted, "NEW_PLANTS", plants)
    with pytest.raises(ValueError, match="zip"):
        not_restricted.c7({new_plant_key(c): _frame() for c in NEW_PLANTS}, J)


def test_c7_rows() -> None:
    frames = {new_plant_key(c): _frame(offset_post=[0.01, 0.2, 0.03, 0.04]) for c in NEW_PLANTS}
    evidence, sweeps = not_restricted.c7(frames, J)
    rows = _rows(evidence)
    assert [rows[f"C7{x}"]["n_pass"] for x in "abcde"] == [3] * 5
    assert evidence["C7c"].facts["case_text"] == list(NEW_PLANTS.values())[2][0]
    assert sweeps["c7_plants"]["case"].tolist() == [c for c in NEW_PLANTS for _ in range(N)]
    assert sweeps["c7_plants"].index.equals(pd.RangeIndex(N * len(NEW_PLANTS)))
    closed = not_restricted.c7(frames, JC)[0]  # τ = 0.02: 0.01 only
    assert [_rows(closed)[f"C7{x}"]["n_pass"] for x in "abcde"] == [1] * 5


# ---------------------------------------------------------------- C6
def _c6_frames() -> dict[RunKey, pd.DataFrame]:
    band = {f"tau_w{w}": [0.5] for w in WINDOWS}  # the 5 % band, whatever the window
    band.update(tau_band=[1.0], setpoint_span=[10.0])

    def cstr(n: int = 1, **cols: Any) -> pd.DataFrame:
        return _frame(n, **{k: v * n for k, v in band.items()}, **cols)

    ok = {"offset_post": [0.1], "max_settling": [10.0], "deterministic": [True]}
    frames = {RunKey("fig8"): cstr(**ok)}
    frames[cstr_noise_key()] = cstr(
        N,
        offset_post=[0.1, 0.2, 0.6, 0.3],  # passes: the first only (settled at 25)
        max_settling=[25.0, 26.0, 10.0, 10.0],
        in_bounds=[True, True, True, False],
        sat_frac=[0.1, 0.2, 0.3, 0.4],
        dead_zone_skips=[1, 2, 3, 4],
        skips_at_bound=[0, 1, 1, 2],
    )
    frames[cstr_noise_key(dead_zone=0.0)] = cstr(N, offset_post=[0.1] * N)
    for ts in CSTR_TS:
        for dz in CSTR_DEAD_ZONES:
            bad = ts == 4.0 or dz == 1e-2
            frames[cstr_sweep_key(ts, dz)] = cstr(
                in_bounds=[not (ts == 4.0 and dz == RLSConfig.dead_zone)],
                offset_post=[0.9 if bad else 0.1],
                max_settling=[30.0 if (ts, dz) == (0.25, RLSConfig.dead_zone) else 10.0],
                skips_counted=[10 * (1 + CSTR_DEAD_ZONES.index(dz))],
                skips_at_bound=[ts],
                deterministic=[True],
            )
    return frames


def test_c6_rows() -> None:
    evidence, sweeps = good_on_cstr.c6(_c6_frames(), J)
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
    # the deterministic runs (the noise-free default and its grids) are marked so
    det = {rid for rid, x in evidence.items() if x.deterministic}
    assert det == {"C6a", "C6d", "C6e"}
    # the power model of the offset part: noise-free rows see anything beyond 0.5 K; the
    # noisy ones have the measurement noise's standard error of a 10-sample mean
    assert rows["C6a"]["detectable"] == 0.5 and rows["C6d"]["detectable"] == 0.5
    noise = evidence["C6b"].noise
    assert noise is not None and noise.sigma == pytest.approx(0.1 / np.sqrt(10))
    assert rows["C6b"]["detectable"] == pytest.approx(detectable(noise, 0.5, 4))
    sweep = sweeps["cstr_ts_dead_zone"]
    assert list(sweep.columns[:2]) == ["Ts_min", "dead_zone"]
    assert sweep["Ts_min"].is_monotonic_increasing and len(sweep) == 15
    assert sweep.index.equals(pd.RangeIndex(15))
    c6 = sweeps["c6_cstr"]
    assert c6["noise_std"].tolist() == [0.0] + [CSTR_NOISE_STD] * 2 * N
    assert c6["dead_zone"].tolist() == [RLSConfig.dead_zone] * (1 + N) + [0.0] * N
    assert c6.index.equals(pd.RangeIndex(1 + 2 * N))
    assert CSTRConfig.Ts_min in CSTR_TS


def test_c6_keeps_its_band_under_the_closed_loop_threshold() -> None:
    """The CSTR's τ is a settling band, not noise: X1 does not move it (C6d's failures
    neither)."""
    closed, _ = good_on_cstr.c6(_c6_frames(), JC)
    default, _ = good_on_cstr.c6(_c6_frames(), J)
    for rid in ("C6a", "C6b", "C6c", "C6d", "C6e"):
        assert closed[rid].limit == 0.5, rid
        assert closed[rid].facts == default[rid].facts, rid
        np.testing.assert_array_equal(closed[rid].passed, default[rid].passed)


def test_c6_with_another_window() -> None:
    frames = _c6_frames()
    key = cstr_noise_key()
    frames[key] = frames[key].assign(segs=_segs([0.1, -0.4, 0.6, 0.3]))
    for k in [k for k in frames if k.experiment == "fig8" and k != key]:
        frames[k] = frames[k].assign(segs=_segs([0.7] * len(frames[k])))
    evidence, _ = good_on_cstr.c6(frames, J5)
    np.testing.assert_allclose(evidence["C6b"].values, [0.1, 0.4, 0.6, 0.3])
    assert list(evidence["C6b"].passed) == [True, False, False, False]
    assert evidence["C6d"].facts["failures"].count("offset 0.7 K") == len(CSTR_TS)


def test_c6_with_no_failure_says_none() -> None:
    frames = _c6_frames()
    for ts in CSTR_TS:
        for dz in CSTR_DEAD_ZONES:
            frames[cstr_sweep_key(ts, dz)] = _frame(
                1, offset_post=[0.1], tau_w10=[0.5], tau_band=[1.0]
            )
    evidence, _ = good_on_cstr.c6(frames, J)
    assert evidence["C6d"].facts["failures"] == evidence["C6e"].facts["failures"] == "none"


# ---------------------------------------------------------------- the whole table from frames
def _c1_c4_frames(n4: int = N, n4_pass: int = 3) -> dict[RunKey, pd.DataFrame]:
    ratios, act = [1.25, 0.8, 1.24, 0.81, 1.26, 0.79], [1.01, 1.0, 0.99, 2.0, 3.0, 0.0]
    return {**_c1_frames(ratios, act), **_c4_frames(n4, n4_pass)}


def test_judge_claims_builds_each_claims_rows_and_summary_in_table_order() -> None:
    frames = _c1_c4_frames()
    out = ev.judge_claims(frames, ["C4", "C1"], disturbances=False)
    table = out.table
    assert list(table.columns) == COLUMNS
    assert table["claim"].tolist() == ["C1", "C1a", "C1b", "C1c", "C1d", "C4", "C4a", "C4b", "C4c"]
    by_id = table.set_index("claim")
    # each row is its evidence function's, built with the default analysis
    expected = {
        **_rows(similar_on_linear.c1(frames, J)[0]),
        **_rows(good_on_bilinear.c4(frames, J)[0]),
    }
    for rid, r in expected.items():
        for col in ("n", "n_pass", "verdict", "threshold", "reason", "deterministic"):
            assert by_id.loc[rid, col] == r[col], (rid, col)
    # a summary: n = the runs behind its claim (fig1, fig2 and their noise-free runs; model
    # 4's NLGPC and GPC sweep), n_pass = its counted sub-claims reproduced
    assert by_id.loc["C1", "rule"] == by_id.loc["C4", "rule"] == SUMMARY
    assert by_id.loc["C1", "n"] == 6 + 6 + 1 + 1
    assert by_id.loc["C4", "n"] == N + N * len(GPC_LAMBDAS)
    assert by_id.loc["C4", "verdict"] == PARTLY and by_id.loc["C4a", "verdict"] == PARTLY
    assert out.n_runs == sum(len(df) for df in frames.values()) and out.frames is frames
    assert set(out.sweeps) == {"c1_model1", "c4_model4", "gpc_lambda", "gpc_tuning_summary"}
    assert set(out.sweeps["gpc_lambda"]["plant"]) == {"model4"}
    only = ev.judge_claims(frames, ["C1"], disturbances=False)
    assert only.table["claim"].tolist() == ["C1", "C1a", "C1b", "C1c", "C1d"]
    assert set(only.sweeps) == {"c1_model1"}  # no GPC sweep of C1
    with pytest.raises(ValueError, match=r"^claims: unknown \['C9'\], choose from \['C1'"):
        ev.judge_claims(frames, ["C1", "C9"])


def test_judge_claims_applies_the_analysis_cuts_to_rows_and_summaries() -> None:
    """X3: 17 of 20 seeds is 'partly' at the default 0.9 cut-off and 'reproduced' at 0.8;
    its interval (0.64–0.95) holds both, and the summary rests on the one its cuts name."""
    frames = _c1_c4_frames(20, 17)
    default = ev.judge_claims(frames, ["C4"], disturbances=False).table.set_index("claim")
    loose = ev.judge_claims(
        frames, ["C4"], DEFAULT.with_(cuts=Cuts(0.8, 0.2)), disturbances=False
    ).table.set_index("claim")
    assert default.loc["C4a", "verdict"] == default.loc["C4", "verdict"] == PARTLY
    assert loose.loc["C4a", "verdict"] == loose.loc["C4", "verdict"] == REPRODUCED
    assert bool(loose.loc["C4a", "borderline"]) and bool(loose.loc["C4", "borderline"])
    assert loose.loc["C4", "reason"].endswith(" The verdict rests on borderline C4a.")
    # at 0.9 the same seeds rest on the other cut-off: the summary rests on C4a either way
    assert default.loc["C4", "reason"].endswith(" The verdict rests on borderline C4a.")


def test_judge_claims_takes_the_closed_loop_reference_from_gpc_on_model_1() -> None:
    """X1 closed_loop: the 99th percentile of fig2's offsets (0.02 on every seed) at fig2's
    τ (0.05) scales model 4's open-loop τ (0.1) to 0.04."""
    frames = _c1_c4_frames()
    frames[RunKey("fig7")] = frames[RunKey("fig7")].assign(
        tau_w10=0.1, offset_post=[0.03, 0.04, 0.05, 0.5]
    )
    frames[RunKey("fig1")] = frames[RunKey("fig1")].assign(offset_post=1.0, tau_w10=1.0)
    table = ev.judge_claims(frames, ["C4"], CLOSED, disturbances=False).table.set_index("claim")
    assert table.loc["C4a", "threshold_value"] == pytest.approx(0.04)
    assert table.loc["C4a", "n_pass"] == 2
    open_loop = ev.judge_claims(frames, ["C4"], disturbances=False).table.set_index("claim")
    assert open_loop.loc["C4a", "threshold_value"] == 0.1
    del frames[RunKey("fig2")]
    with pytest.raises(ValueError, match="needs the runs of claim C1"):
        ev.judge_claims(frames, ["C4"], CLOSED, disturbances=False)
    assert len(ev.judge_claims(frames, ["C4"], disturbances=False).table) == 4  # not needed


def test_judge_claims_with_and_without_the_disturbance_rows(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    calls: list[Analysis] = []

    def disturbance_evidence(frames: Any, analysis: Analysis, taus: Taus) -> Any:
        calls.append(analysis)
        return _disturbance_evidence_stub()

    monkeypatch.setattr(disturbance_claims, "disturbance_evidence", disturbance_evidence)
    frames = _c5_frames()
    dist = [r.id for r in ROWS if r.id.startswith("C5-")]
    without = ev.judge_claims(frames, ["C5"], disturbances=False).table
    assert calls == [] and not without["claim"].str.startswith("C5-").any()
    assert without["claim"].tolist() == ["C5", "C5a", "C5b", "C5c", "C5d", "C5e", "C5λ"]
    five = Analysis(window=5)
    table = ev.judge_claims(frames, ["C5"], five).table  # the disturbance rows by default
    assert calls == [five]
    assert table["claim"].tolist() == ["C5", "C5a", "C5b", "C5c", "C5d", "C5e", "C5λ", *dist]
    assert (table.set_index("claim").loc[dist, "n_pass"] == 1).all()
    # the summary's n: the mismatch runs (5 cases × 4 seeds), their noise-free runs and the
    # λ runs (5 each); the disturbance runs belong to their own rows, not to C5's n
    assert table.set_index("claim").loc["C5", "n"] == 5 * N + 5 + 5
    extra = {RunKey("fig3", (), DISTURBANCE_GROUP): _frame(7)}
    with_dist = ev.judge_claims({**frames, **extra}, ["C5"], five).table.set_index("claim")
    assert with_dist.loc["C5", "n"] == 5 * N + 5 + 5


# ---------------------------------------------------------------- the runs, by stage
def _executor(calls: list[tuple[list[RunKey], list[tuple[int, ...]], int]]) -> Any:
    """A stand-in for claims.execute.execute: records each call; GPC's IAE is lowest at λ = 10."""

    def execute(tasks: Sequence[Task], workers: int) -> dict[RunKey, pd.DataFrame]:
        calls.append(([t.key for t in tasks], [t.seeds for t in tasks], workers))
        out = {}
        for t in tasks:
            iae = 1.0 if t.key.get("controller.lam") == 10.0 else 5.0
            out[t.key] = _frame(len(t.seeds), seed=list(t.seeds), iae_post=[iae] * len(t.seeds))
        return out

    return execute


def test_run_claims_runs_stage_2_at_each_claims_best_lambda(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def no_simulation(*args: Any) -> None:
        raise AssertionError("execute.execute called instead of execute_fn")

    monkeypatch.setattr(ev, "execute", no_simulation)
    calls: list[Any] = []
    frames = ev.run_claims(
        np.array([3, 1]), workers=1, claims=("C3", "C2"), execute_fn=_executor(calls)
    )
    assert len(calls) == 3
    stage1, stage2, stage3 = calls
    assert stage1[0] == [t.key for t in plan_stage1(("C2", "C3"), (3, 1))]
    assert stage1[1][0] == (3, 1) and all(type(s) is int for s in stage1[1][0])
    assert stage1[2] == stage2[2] == 1
    best = [gpc_key(gp, 10.0, v) for gp in ("fig4", "fig6") for v in GPC_VARIANTS]
    assert stage2[0] == best
    # stage 3: the best-tuned GPC's (here λ = 10 itself) and the map's persistence runs
    assert stage3[0] == [
        k
        for c, gp in (("C2", "fig4"), ("C3", "fig6"))
        for key in (gpc_key(gp, 10.0), map_key_of(stage1[0], c))
        for k in persist_keys(key)
    ]
    assert stage3[1] == [(3, 1)] * 12
    assert all(k.group == PERSIST_GROUP for k in stage3[0]) and len(stage3[0]) == 12
    assert set(frames) == set(stage1[0]) | set(best) | set(stage3[0])


def test_run_claims_defaults_extra_settings_and_bad_input(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(ev, "execute", None)  # never the real runs here
    calls: list[Any] = []
    frames = ev.run_claims(claims=["C1"], execute_fn=_executor(calls))
    (keys, seeds, workers), *rest = calls
    assert seeds[0] == tuple(range(ev.DEFAULT_SEEDS)) and workers == 2
    assert keys == [
        RunKey("fig1"),
        RunKey("fig2"),
        *(RunKey(e, (NOISE_FREE,)) for e in ("fig1", "fig2")),
    ]
    assert rest == [([], [], 2), ([], [], 2)]  # stages 2 and 3 have nothing to run for C1
    assert set(frames) == set(keys)
    # extra settings reach the executor; the records come back under the claims' own keys
    calls.clear()
    noisy = ("plant.noise_var", 0.5)
    frames = ev.run_claims(
        [0], claims=["C1"], extra=lambda key: (noisy,), execute_fn=_executor(calls)
    )
    assert all(noisy in k.settings for k in calls[0][0])
    assert set(frames) == set(keys)
    # the disturbance runs with C5 by default, not when left out
    calls.clear()
    ev.run_claims([0], claims=["C5"], execute_fn=_executor(calls))
    assert any(k.group == DISTURBANCE_GROUP for k in calls[0][0])
    calls.clear()
    ev.run_claims([0], claims=["C5"], disturbances=False, execute_fn=_executor(calls))
    assert not any(k.group == DISTURBANCE_GROUP for k in calls[0][0])
    with pytest.raises(ValueError, match=r"^seeds: must name at least one seed$"):
        ev.run_claims([], execute_fn=_executor(calls))
    with pytest.raises(ValueError, match=r"^claims: unknown \['C8'\]"):
        ev.run_claims([0], claims=["C8"], execute_fn=_executor(calls))


def test_claim_ids_keep_the_tables_order() -> None:
    assert ev._claim_ids(["C7", "C1", "C3"]) == ("C1", "C3", "C7")
    assert ev._claim_ids(ev.CLAIM_IDS) == ev.CLAIM_IDS
    with pytest.raises(ValueError, match=r"^claims: unknown \['C0', 'x'\], choose from \["):
        ev._claim_ids(["C1", "C0", "x"])


def test_row_runs_names_the_runs_each_row_is_judged_on() -> None:
    dist = ev.row_runs("C5-load-model2")
    assert dist(RunKey("fig3", (), DISTURBANCE_GROUP)) and not dist(
        mismatch_key("model2_first_order_A")
    )
    mapped = ev.row_runs("C3e-map")
    assert mapped(RunKey("fig5")) and mapped(map_best_key("C3", map_best_settings(["C3"])["C3"]))
    assert not mapped(RunKey("fig3")) and not mapped(RunKey("fig5", (), "c5"))
    assert not mapped(gpc_key("fig6", 1.0))  # the claim's own GPC sweep is not this row's
    assert ev.row_runs("C2d-map")(RunKey("fig3"))
    c2 = ev.row_runs("C2a")
    assert (
        c2(gpc_key("fig4", 1.0))
        and c2(RunKey("fig3"))
        and not c2(map_best_key("C2", map_best_settings(["C2"])["C2"]))
    )
    assert ev.row_runs("C5a")(mismatch_key("model2_first_order_A"))
    assert not ev.row_runs("C5a")(RunKey("fig3", (), DISTURBANCE_GROUP))
    assert ev.row_runs("C1a")(RunKey("fig1", (NOISE_FREE,))) and not ev.row_runs("C1a")(
        RunKey("fig3")
    )


def test_a_reading_of_the_period_leaves_the_persistence_runs_long() -> None:
    """A2's period reaches every run but the persistence runs' long segments; the reading's
    other settings reach those too, and the runs come back under their own keys."""
    from experiments.claims.execute import with_extra
    from experiments.claims.keys import Task

    seen: list[RunKey] = []

    def fake(tasks: Any, workers: int) -> dict[RunKey, pd.DataFrame]:
        seen.extend(t.key for t in tasks)
        return {t.key: pd.DataFrame({"k": [str(t.key)]}) for t in tasks}

    long = persist_key(gpc_key("fig4", 1.0))
    plain = gpc_key("fig4", 1.0)
    reading = (("period", 25), ("plant.noise_var", 1e-4))
    out = with_extra(fake, lambda key: reading)([Task(long, (0,)), Task(plain, (0,))], 1)
    assert seen == [long.with_(("plant.noise_var", 1e-4)), plain.with_(*reading)]
    assert long.get("period") == 400 and set(out) == {long, plain}
