"""Tests of the claim evaluation (experiments/claims/, method §11): runs, metrics, table."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd
import pytest

from experiments.app.build import run_config
from experiments.app.compose import compose_config
from experiments.app.settings import with_seed
from experiments.claims import CLAIMS, COLUMNS, GPC_LAMBDAS, VERDICTS, evaluate_claims, execute
from experiments.claims.execute import run_task
from experiments.claims.headline import HEADLINE_COLUMNS, HEADLINES
from experiments.claims.keys import RunKey, Task
from experiments.claims.records import is_deterministic
from experiments.claims.verdict import FINDINGS
from nlgpc.loop import Result
from nlgpc.metrics import window_metrics
from nlgpc.noise import NOISE_K, lambda_bias, offset_noise_threshold

# --- closed forms behind the thresholds --------------------------------------------------------


def test_offset_threshold_white_noise():
    # A = 1: the 10-sample mean of white noise has standard error σ/√10.
    assert offset_noise_threshold([1.0], 1e-3) == pytest.approx(NOISE_K * math.sqrt(1e-3 / 10))


def test_offset_threshold_ar1_closed_form():
    # v = ξ/(1 − a q^-1): Var(mean of n) = σ²/(1−a²)/n² · [n + 2 Σ_{k=1}^{n−1} (n−k) a^k].
    a, s2, n = 0.7, 1e-3, 10
    var = s2 / (1 - a**2) / n**2 * (n + 2 * sum((n - k) * a**k for k in range(1, n)))
    assert offset_noise_threshold([1.0, -a], s2) == pytest.approx(NOISE_K * math.sqrt(var))


def test_offset_threshold_rejects_unstable_A():
    with pytest.raises(ValueError, match="stable"):
        offset_noise_threshold([1.0, -1.2], 1e-3)


def test_lambda_bias_matches_a_fixed_model_run():
    """NLGPC's weight on x (eq. 33) leaves w·κ/(1+κ) at steady state: run it and compare."""
    lam = 1.0
    cfg = compose_config(
        ["experiment=fig1", "estimator=fixed", "plant.noise_var=0", f"controller.lam={lam}"]
    )
    result, _ = run_config(cfg)
    got = window_metrics(result)["offset_post"]
    want = lambda_bias(list(cfg.plant.A), lam, cfg.controller.N1, cfg.controller.N2, 0, 1.0)
    assert want > 0.05  # large enough that the check means something
    assert got == pytest.approx(want, rel=1e-3)
    assert lambda_bias(list(cfg.plant.A), 0.0, 2, 3, 0, 1.0) == 0.0


# --- the windowed metrics ------------------------------------------------------------------


def _synthetic(cfg, y: np.ndarray, u: np.ndarray) -> Result:
    n = y.size
    w = np.where((np.arange(n) // 50) % 2 == 0, 1.0, 0.0)
    return Result(
        t=np.arange(n, dtype=float),
        w=w,
        y=y,
        u=u,
        x=u.copy(),
        yhat=np.zeros((n, 2)),
        theta=np.zeros((n, 1)),
        param_names=["a1"],
        horizon=(cfg.controller.N1, cfg.controller.N2),
        samples=n,
        bounds=(-100.0, 100.0),
    )


def test_window_metrics_on_a_known_trajectory():
    cfg = compose_config(["experiment=fig1"])
    n = 200
    w = np.where((np.arange(n) // 50) % 2 == 0, 1.0, 0.0)
    y = w - 0.1  # a constant offset of 0.1 everywhere
    y[10] = 5.0  # a start-up spike: outside the post-start-up window
    u = np.zeros(n)
    u[120] = 1.0  # one input move, far from any setpoint change
    m = window_metrics(_synthetic(cfg, y, u))
    assert m["t_post"] == 50
    assert m["offset_post"] == pytest.approx(0.1)
    assert m["mean_offset_post"] == pytest.approx(0.1)
    assert m["iae_post"] == pytest.approx(0.1 * 150)
    assert m["excursion_post"] == pytest.approx(0.1)  # y = −0.1 is 0.1 ranges below 0
    assert m["max_abs_y"] == 5.0
    assert m["act_change"] == 0.0
    assert m["act_between"] > 0.0
    assert m["in_bounds"] == 1.0


def test_window_metrics_count_activity_around_changes():
    cfg = compose_config(["experiment=fig1"])
    n = 200
    w = np.where((np.arange(n) // 50) % 2 == 0, 1.0, 0.0)
    u = np.zeros(n)
    u[99] = 2.0  # moves inside [100 − N2, 100 + N2)
    m = window_metrics(_synthetic(cfg, w.copy(), u))
    assert m["act_change"] > 0.0
    assert m["act_between"] == 0.0
    assert m["offset_post"] == 0.0


def test_dead_zone_count_agrees_with_the_estimator():
    """The skips reconstructed from u match the estimator's counter (first d + 2 excepted)."""
    (rec,) = run_task(Task(RunKey("fig8"), (0,)))
    assert rec["dead_zone_skips"] > 0
    assert 0 <= rec["dead_zone_skips"] - rec["skips_counted"] <= 2
    assert rec["skips_at_bound"] <= rec["skips_counted"]


def test_a_seed_set_on_a_composed_config_equals_composing_it():
    base = compose_config(["experiment=fig3"])
    base.seed = 3
    assert base == compose_config(["experiment=fig3", "seed=3"])


# --- the table -------------------------------------------------------------------------------


def test_workers_do_not_change_the_numbers():
    one = evaluate_claims(seeds=range(2), workers=1, claims=("C1", "C4"))
    two = evaluate_claims(seeds=range(2), workers=2, claims=("C4", "C1"))
    pd.testing.assert_frame_equal(one.table, two.table)
    assert one.sweeps.keys() == two.sweeps.keys()
    for key in one.sweeps:
        pd.testing.assert_frame_equal(one.sweeps[key], two.sweeps[key])
    assert list(one.table.columns) == COLUMNS
    assert one.table["claim"].tolist() == [
        "C1",
        "C1a",
        "C1b",
        "C1c",
        "C1d",
        "C4",
        "C4a",
        "C4b",
        "C4c",
    ]
    # 2 seeds x (fig1, fig2, fig7, model4_gpc at 7 λ) + 2 noise-free runs
    assert one.n_runs == 22
    assert set(one.table["n"].iloc[[1, 2, 4, 6]]) == {2}
    assert one.table["kind"].tolist()[-2:] == ["finding", "finding"]  # C4b, C4c: sign tests


def test_bad_arguments():
    with pytest.raises(ValueError, match="claims"):
        evaluate_claims(seeds=range(1), claims=("C9",))
    with pytest.raises(ValueError, match="seeds"):
        evaluate_claims(seeds=[], claims=("C1",))
    with pytest.raises(ValueError, match="workers"):
        evaluate_claims(seeds=range(1), workers=0, claims=("C1",))


def test_every_claim_has_a_row_and_an_allowed_verdict():
    """On the committed table and sweeps: ``make test``'s regression (experiments.checks.
    compare) re-runs the whole evaluation and fails unless it gives them again, so this is
    the code's output without a second run of its 102 configurations here."""
    from experiments.app.io import RESULTS
    from experiments.claims.assemble import CLAIMS_CSV, SWEEPS

    t = pd.read_csv(RESULTS / CLAIMS_CSV)
    sweeps = {p.stem: pd.read_csv(p) for p in (RESULTS / SWEEPS).glob("*.csv")}
    assert list(t.columns) == COLUMNS + HEADLINE_COLUMNS  # the headline after the table's
    assert set(CLAIMS) <= set(t["claim"])
    assert set(t["verdict"]) <= set(VERDICTS) | set(FINDINGS)
    assert set(t["headline"]) <= set(HEADLINES)  # "depends" is legal only there
    for c in CLAIMS:  # a summary row and at least one sub-claim
        assert (t["claim"] == c).sum() == 1
        assert t["claim"].str.match(rf"^{c}.$").sum() >= 1
    assert t["reason"].str.len().min() > 20
    lam = sweeps["gpc_lambda"]
    for plant in ("model2", "model3"):
        assert set(GPC_LAMBDAS) <= set(lam.loc[lam["plant"] == plant, "lam"])
    assert {"c1_model1", "cstr_ts_dead_zone", "nlgpc_lambda_bias", "c7_plants"} <= set(sweeps)


# --- batched tasks -----------------------------------------------------------------------------


def _same_record(batched: dict, single: dict) -> None:
    assert list(batched) == list(single)
    for k, b in batched.items():
        s = single[k]
        if k == "segs":  # (start, level, offsets per window) per segment
            assert [x[:2] for x in b] == [x[:2] for x in s]
            got = np.array([x[2] for x in b], dtype=float)
            want = np.array([x[2] for x in s], dtype=float)
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
        elif isinstance(s, float) and isinstance(b, float):
            if math.isnan(s) or math.isinf(s):
                assert b == s or (math.isnan(b) and math.isnan(s)), k
            else:
                assert b == pytest.approx(s, rel=1e-9, abs=1e-12), k
        else:
            assert b == s, k


def run_task_single(task: Task) -> list[dict[str, Any]]:
    """run_task's records from one single run per seed (the batch's reference)."""
    overrides = list(task.key.overrides())
    cfg = compose_config(overrides)
    out = []
    for s in task.seeds[:1] if is_deterministic(cfg) else task.seeds:
        result, row = run_config(with_seed(cfg, s))  # run_config never mutates cfg
        out.append(execute._record(task, overrides, cfg, result, row))
    return out


@pytest.mark.parametrize(
    "key",
    [
        RunKey("fig3"),  # NLGPC on model 2, adaptive
        RunKey("fig4", (("controller.lam", 0.0001),)),  # GPC loosely tuned: runs stop early
        RunKey("fig8", (("plant.noise_std", 0.1),)),  # the CSTR (RK4) with measurement noise
        RunKey("fig3", (("controller.model.nB", "[1]"),), "c5"),  # a mismatched structure
    ],
    ids=str,
)
def test_a_tasks_batched_records_equal_its_single_run_records(key):
    """run_task runs a task's seeds as one batch; each record is the single run's (1e-9)."""
    task = Task(key, (0, 1, 4, 9))
    batched, single = run_task(task), run_task_single(task)
    assert [r["seed"] for r in batched] == [0, 1, 4, 9]
    assert len(batched) == len(single)
    for b, s in zip(batched, single, strict=True):
        _same_record(b, s)


def test_default_seeds_are_200_in_the_claims_and_in_reproduce():
    from experiments.claims.evaluate import DEFAULT_SEEDS
    from experiments.paper.reproduce import DEFAULT_SEEDS as REPRODUCE_SEEDS

    assert DEFAULT_SEEDS == REPRODUCE_SEEDS == 200
    assert tuple(evaluate_claims.__defaults__[0]) == tuple(range(200))  # type: ignore[index]


def test_claims_seeds_round_trip(tmp_path):
    from experiments.claims.assemble import read_claims_seeds, write_claims_seeds

    assert read_claims_seeds(tmp_path) is None
    write_claims_seeds(range(0, 200), tmp_path)
    assert read_claims_seeds(tmp_path) == range(0, 200)
    with pytest.raises(ValueError, match="seeds"):
        write_claims_seeds([0, 2], tmp_path)


@pytest.mark.parametrize(
    "overrides",
    [
        ["experiment=fig3"],
        ["experiment=fig1", "plant.noise_var=0"],  # noise-free: the 1 % floor, not 0
        ["experiment=fig8"],
        ["experiment=fig8", "plant.noise_std=0.1"],
    ],
)
def test_claims_and_run_status_share_one_offset_threshold(overrides: list[str]) -> None:
    """The claims' τ is the run status's τ (it was once computed twice, without the floor)."""
    from experiments.app.build import run_offset_threshold
    from experiments.app.compose import compose_config
    from experiments.claims.thresholds import thresholds

    cfg = compose_config(overrides)
    tau = thresholds(cfg)["tau_offset"]
    assert tau == run_offset_threshold(cfg) and tau > 0


def test_a_deterministic_task_runs_once():
    """A noise-free configuration is one run whatever seeds its task names (method §11.2);
    adding noise to it gives every seed."""
    one = run_task(Task(RunKey("fig8"), (0, 1, 2)))
    assert [r["seed"] for r in one] == [0] and one[0]["deterministic"]
    noisy = run_task(Task(RunKey("fig1"), (0, 1, 2)))
    assert [r["seed"] for r in noisy] == [0, 1, 2] and not noisy[0]["deterministic"]


def test_segment_table_holds_the_window_metrics_offsets():
    """records.segment_table's default-window offsets are window_metrics' (X2 re-judges them)."""
    from experiments.claims.analysis import DEFAULT, WINDOWS, Analysis, max_offsets, mean_offsets

    recs = pd.DataFrame(run_task(Task(RunKey("fig3"), (0, 1, 2))))
    stored = recs["offset_post"].to_numpy()
    # recomputed from the segments with the default window: the stored metric, not a copy of it
    fake = DEFAULT.with_(window=WINDOWS[0])
    assert fake == DEFAULT
    recomputed = max_offsets(recs, DEFAULT, first=recs["t_post"].to_numpy())
    np.testing.assert_allclose(recomputed, stored, rtol=1e-12)
    np.testing.assert_allclose(mean_offsets(recs, DEFAULT), recs["mean_offset_post"], rtol=1e-12)
    longer = max_offsets(recs, Analysis(window=20))
    assert not np.allclose(longer, stored)  # another window, other offsets
    assert recs["tau_w20"].iloc[0] < recs["tau_w10"].iloc[0] < recs["tau_w5"].iloc[0]
