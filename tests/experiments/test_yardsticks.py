"""experiments/studies/yardsticks*.py: the floors, the limit, the paired ratios, their spread,
the figures."""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from experiments.app.build import run_config
from experiments.app.compose import compose_config
from experiments.app.post import t_post
from experiments.checks.path import MACHINE
from experiments.claims.rows import quantile
from experiments.studies import yardsticks as ys
from experiments.studies import yardsticks_figures as yf
from experiments.studies import yardsticks_limit as yl
from experiments.studies import yardsticks_runs as yr


@pytest.fixture(autouse=True)
def _one_blas_thread() -> Iterator[None]:
    """As the study runs (SLSQP and L-BFGS-B are many times slower on a loaded machine
    with OpenBLAS threads)."""
    with ys.one_blas_thread():
        yield


@pytest.fixture
def short_sweep(monkeypatch: pytest.MonkeyPatch) -> None:
    """The horizon sweep cut to N2 ∈ {3, 10}, the multistart one to N2 = 10 (the long
    horizons take seconds each)."""
    monkeypatch.setattr(ys, "HORIZONS", (3, 10))
    monkeypatch.setattr(ys, "MULTISTART_HORIZONS", (10,))


def test_rows_and_ratios_noise_free_model1(short_sweep: None) -> None:
    runs = ys.model_runs("model1", False, [0])
    rows = pd.DataFrame(ys.model_rows("model1", False, runs, {})).set_index("controller")
    sweep = {"nmpc_local_N3", "nmpc_local_N10", "nmpc_multistart_N10"}
    assert set(rows.index) == {*yr.ADAPTIVE, *yr.FLOORS, "nmpc_multistart", *sweep}
    # IPOPT's record on the NMPC rows only: one solve per step (local; the multistart
    # one MULTISTART per step, one fewer at t = 0), none at the cap
    nm = rows.index.str.startswith("nmpc")
    assert rows.loc[~nm, list(ys.SOLVE_COLUMNS)].isna().all().all()
    assert rows.loc["nmpc_local", "solves"] == 200
    assert rows.loc["nmpc_multistart", "solves"] == ys.MULTISTART * 200 - 1
    assert (rows.loc[nm, "solves_capped"] == 0).all()
    assert (rows.loc[nm, "solve_ms_max"] >= rows.loc[nm, "solve_ms_median"]).all()
    assert rows["noise_floor_post"].isna().all()  # noise-free: no noise floor
    assert rows.loc["nmpc_local", "ratio_to_nmpc_local"] == 1.0
    assert rows.loc["nlgpc_fixed", "ratio_to_nlgpc_fixed"] == 1.0
    assert rows["ratio_to_optimal"].isna().all()  # no limit given: no ratio to it
    # the floor's IAE is the single run's, computed here from its trajectory
    res, _ = run_config(
        compose_config(
            ["plant=model1", "controller=nmpc", "estimator=fixed", "plant.noise_var=0.0"]
        )
    )
    e = np.abs(res.w - res.y)[t_post(res.schedule) :]
    iae = float(e.sum())
    assert rows.loc["nmpc_local", "median_iae_post"] == pytest.approx(iae, rel=1e-12)
    w = res.schedule[t_post(res.schedule) :]
    assert rows.loc["nmpc_local", "median_iae_post_high"] == pytest.approx(
        e[w == 1.0].sum(), rel=1e-12
    )
    assert rows.loc["nmpc_local", "median_iae_post_low"] == pytest.approx(
        e[w == 0.0].sum(), rel=1e-12
    )
    whole = float(np.abs(res.w - res.y)[1:].sum())  # from y(1), the first output u moves
    assert rows.loc["nmpc_local", "median_iae_whole"] == pytest.approx(whole, rel=1e-12)
    want = rows.loc["nlgpc_adaptive", "median_iae_post"] / iae
    assert rows.loc["nlgpc_adaptive", "ratio_to_nmpc_local"] == pytest.approx(want, rel=1e-12)
    # one seed: the spread is the median itself
    assert (
        rows.loc["nlgpc_adaptive", "ratio_to_nmpc_local_q10"]
        == rows.loc["nlgpc_adaptive", "ratio_to_nmpc_local"]
    )
    # the sweep ran with N1 = 1 and Nu = N2; the floor with Table 1's horizons
    assert rows.loc["nmpc_local_N10", ["N1", "N2", "Nu"]].tolist() == [1.0, 10.0, 10.0]
    assert rows.loc["nmpc_local", ["N1", "N2", "Nu"]].tolist() == [2.0, 3.0, 1.0]


def test_unstable_controller_has_an_infinite_ratio_and_lam1_does_not() -> None:
    """Model 2 noise-free: only the rows asserted on and their floor are run (each row of
    model_rows depends on its own runs and the floors'; every configuration is run in
    :func:`test_rows_and_ratios_noise_free_model1`)."""
    wanted = {"gpc_adaptive", "gpc_adaptive_lam1", "nmpc_local"}
    configs = ys.model_configs("model2", False)
    assert wanted <= set(configs)
    runs = {name: ys.iae_runs(ov, [0]) for name, ov in configs.items() if name in wanted}
    rows = pd.DataFrame(ys.model_rows("model2", False, runs, {})).set_index("controller")
    assert rows.loc["gpc_adaptive", "unstable_frac"] == 1.0  # Table 1's λ leaves the envelope
    assert math.isinf(rows.loc["gpc_adaptive", "ratio_to_nmpc_local"])
    assert rows.loc["gpc_adaptive_lam1", "unstable_frac"] == 0.0  # λ = 1 stays inside
    assert rows.loc["gpc_adaptive_lam1", "lam"] == ys.GPC_LAM1
    # λ = 1 is a different run from Table 1's GPC and from NLGPC
    assert 1.0 < rows.loc["gpc_adaptive_lam1", "ratio_to_nmpc_local"] < math.inf


def test_the_limit_row_is_its_replay_through_the_plant() -> None:
    """Model 1's limit (fast: it is deadbeat): the row's numbers come from the plant's own
    steps with the solver's inputs, which agree with the solver's outputs."""
    runs = {"nlgpc_adaptive": ys.iae_runs(["experiment=fig1", "plant.noise_var=0.0"], [0])}
    lr = ys.solve_limit("model1", runs["nlgpc_adaptive"].u)
    assert lr.replay_error < 1e-12
    assert lr.limit.first == 50 and lr.limit.iae < yl.ZERO_IAE
    randoms = {f"random{i:02d}" for i in range(yl.N_STARTS - 4)}
    assert {r.name for r in lr.limit.runs} == {"nlgpc", "static", "rest", "relaxation", *randoms}
    assert len(lr.limit.runs) >= yl.N_STARTS  # issue 25: at least 30 starts
    # the random starts are screened: all but the KEEP best stop after the first stage
    carried = [r for r in lr.limit.runs if r.name in randoms and len(r.stages) > 1]
    assert len(carried) == yl.KEEP
    rows = pd.DataFrame(ys.model_rows("model1", False, runs, {ys.LIMIT: lr})).set_index(
        "controller"
    )
    lim = rows.loc[ys.LIMIT]
    assert lim["median_iae_post"] < yl.ZERO_IAE and lim["lam"] == 0.0
    assert math.isnan(lim["median_offset_post"]) and math.isnan(lim["N2"])
    assert lim["ratio_to_optimal"] == 1.0  # 0 over 0 (both below ZERO_IAE)
    assert math.isinf(rows.loc["nlgpc_adaptive", "ratio_to_optimal"])  # x over 0
    only = ys.solve_limit("model1", runs["nlgpc_adaptive"].u, starts=[lr.limit.start])
    assert only.limit.iae == lr.limit.iae  # the best start alone gives the same limit
    np.testing.assert_array_equal(only.limit.u, lr.limit.u)
    whole = ys.solve_limit("model1", runs["nlgpc_adaptive"].u, "whole", starts=["rest"])
    assert whole.limit.first == 1  # d + 1: the first output an input moves


def test_limit_ratio_treats_a_zero_limit_as_zero() -> None:
    r = ys.limit_ratio(np.array([2.0, math.inf, 4.0]), 2.0)
    assert r.tolist() == [1.0, math.inf, 2.0]
    z = ys.limit_ratio(np.array([1e-9, 0.5, math.inf]), 3e-10)  # a deadbeat limit
    assert z.tolist() == [1.0, math.inf, math.inf]
    assert np.isnan(ys.limit_ratio(np.array([1.0]), math.inf)).all()  # no limit


def test_paired_ratio_marks_unstable_controller_and_floor() -> None:
    r = ys.paired_ratio(np.array([2.0, math.inf, 3.0]), np.array([1.0, 1.0, math.inf]))
    assert r[0] == 2.0 and math.isinf(r[1]) and math.isnan(r[2])


IAE = {  # fake per-seed IAEs of each configuration (4 seeds), keyed by its first override
    "nlgpc_adaptive": [2.0, 4.0, 6.0, 8.0],
    "gpc_adaptive": [math.inf, math.inf, math.inf, 1.0],
    "gpc_adaptive_lam1": [3.0, 3.0, 3.0, math.inf],
    "nlgpc_fixed": [4.0, 1.0, 3.0, 2.0],
    "nmpc": [1.0, 1.0, 1.0, 1.0],
}


def _which(overrides: list[str]) -> str:
    if "controller=nmpc" in overrides:
        return "nmpc"
    if "estimator=fixed" in overrides:
        return "nlgpc_fixed"
    if any(o.startswith("controller.lam=") for o in overrides):
        return "gpc_adaptive_lam1"
    return "gpc_adaptive" if "experiment=fig2" in overrides else "nlgpc_adaptive"


def _fake_runs(v: list[float], lam: float, horizon=(2.0, 3.0, 1.0)) -> ys.Measured:  # type: ignore[no-untyped-def]
    df = pd.DataFrame(
        {
            "iae_post": v,
            "offset_post": [0.0] * len(v),
            "unstable": np.isinf(v),
            "iae_high": [x / 4 for x in v],
            "iae_low": [3 * x / 4 for x in v],
            "iae_whole": [2 * x for x in v],
        }
    )
    return ys.Measured(df, lam, horizon, np.zeros(200), floor=FAKE_FLOOR)


FAKE_FLOOR = (2.0, 8.0)  # the fake noise floor: post-start-up, whole run


FAKE_LIMIT = 0.5  # the fake limit's IAE (a quarter of it on the high level)


@pytest.fixture
def fake(monkeypatch: pytest.MonkeyPatch) -> pd.DataFrame:
    """model_rows on model1 with :data:`IAE` in place of the runs (no simulation) and a
    limit of :data:`FAKE_LIMIT`."""

    def _iae(overrides, seeds):  # type: ignore[no-untyped-def]
        which = _which(list(overrides))
        return _fake_runs(IAE[which][: len(seeds)], 1.0 if which == "gpc_adaptive_lam1" else 1e-4)

    monkeypatch.setattr(ys, "iae_runs", _iae)
    monkeypatch.setattr(ys, "HORIZONS", ())
    limit = ys.LimitRun(None, _fake_runs([FAKE_LIMIT], 0.0, (math.nan,) * 3), 0.0)  # type: ignore[arg-type]
    runs = ys.model_runs("model1", True, range(4))
    return pd.DataFrame(ys.model_rows("model1", True, runs, {ys.LIMIT: limit})).set_index(
        "controller"
    )


def test_ratios_are_paired_per_seed_with_their_spread(fake: pd.DataFrame) -> None:
    r = fake.loc["nlgpc_adaptive"]
    # per seed 2/4, 4/1, 6/3, 8/2: median 3, where the ratio of the medians would be 5/2.5 = 2
    assert r["ratio_to_nlgpc_fixed"] == 3.0
    assert r["ratio_to_nlgpc_fixed_q10"] == pytest.approx(quantile([0.5, 4, 2, 4], 0.1))
    assert r["ratio_to_nlgpc_fixed_q90"] == 4.0
    assert r["ratio_to_nmpc_local"] == 5.0  # median of 2, 4, 6, 8
    assert r["ratio_to_nmpc_local_q10"] == pytest.approx(2 + 0.1 * 3 * 2)
    assert r["ratio_to_nmpc_local_q90"] == pytest.approx(2 + 0.9 * 3 * 2)
    g = fake.loc["gpc_adaptive"]  # three seeds unstable: median and q90 inf, q10 finite
    assert math.isinf(g["ratio_to_nmpc_local"]) and math.isinf(g["ratio_to_nmpc_local_q90"])
    assert g["unstable_frac"] == 0.75
    lam1 = fake.loc["gpc_adaptive_lam1"]  # one seed of four unstable: the median stays finite
    assert lam1["ratio_to_nmpc_local"] == 3.0 and math.isinf(lam1["ratio_to_nmpc_local_q90"])
    # the one noise-free limit pairs with every seed: the ratios are the IAEs over 0.5
    assert r["ratio_to_optimal"] == 10.0  # median of 4, 8, 12, 16
    assert r["ratio_to_optimal_q10"] == pytest.approx(4 + 0.1 * 3 * 4)
    assert r["ratio_to_optimal_high"] == 10.0 and r["ratio_to_optimal_low"] == 10.0
    assert math.isinf(g["ratio_to_optimal"]) and math.isinf(g["ratio_to_optimal_q10"])
    assert ys.LIMIT not in fake.index  # with noise: the limit has no row of its own
    # the noise floor pairs with every seed: IAE / 2 post-start-up, whole IAE (2×) / 8
    assert r["noise_floor_post"] == 2.0 and r["ratio_to_noise_floor"] == 2.5
    assert r["ratio_to_noise_floor_q90"] == pytest.approx((2 + 0.9 * 3 * 2) / 2)
    assert r["ratio_to_noise_floor_whole"] == pytest.approx(10.0 / 8.0)
    assert math.isinf(g["ratio_to_noise_floor"])


def test_noise_floor_of_a_noisy_run_is_the_closed_form() -> None:
    """Model 2 with the paper's noise: d = 0, so the floor is n σ √(2/π) over the
    post-start-up samples and over the run from t = 1 (computed here by hand)."""
    r = ys.iae_runs(["experiment=fig3", "estimator=fixed"], [0, 1])
    n_post = 200 - 50  # the schedule's first change is at t = 50
    assert r.floor[0] == pytest.approx(n_post * math.sqrt(1e-3 * 2 / math.pi), rel=1e-12)
    assert r.floor[1] == pytest.approx(199 * math.sqrt(1e-3 * 2 / math.pi), rel=1e-12)
    assert r.solves == {}  # not an NMPC


def test_figure_data_labels_an_infinite_median_unstable(fake: pd.DataFrame) -> None:
    data = yf.plot_data(fake.reset_index())
    assert set(data["controller"]) == set(yr.ADAPTIVE)  # the floors are not drawn over themselves
    assert len(data) == len(yr.ADAPTIVE) * len(yr.FLOORS)
    lab = data.set_index(["controller", "floor"])["label"]
    assert (lab.loc["gpc_adaptive"] == yf.UNSTABLE).all()
    assert (lab.loc[["nlgpc_adaptive", "gpc_adaptive_lam1"]] == "").all()
    fig = yf.draw(fake.reset_index())
    marks = [t for ax in fig.axes for t in ax.texts if t.get_gid() == "unstable"]
    plt.close(fig)
    assert len(marks) == (data["label"] == yf.UNSTABLE).sum()
    assert all(t.get_text().startswith(yf.UNSTABLE) and "75%" in t.get_text() for t in marks)


@pytest.mark.slow
def test_main_writes_the_same_files_twice(tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Two runs of main() on model 1, the first with the study's worker pool, the second in
    this process (the numbers must not depend on the workers), write the same files.

    Sizes: one seed, the sweep cut to N2 = 3 (its multistart rows are built as in
    :func:`test_rows_and_ratios_noise_free_model1`; nmpc_multistart's random starts are
    here), and each limit from its committed best start alone (as the regression runs it;
    every start is run by :func:`test_the_limit_row_is_its_replay_through_the_plant`):
    every kind of row, file and figure is written, and sameness does not depend on how
    many there are.
    """
    monkeypatch.setattr(ys, "HORIZONS", (3,))
    monkeypatch.setattr(ys, "MULTISTART_HORIZONS", ())
    from experiments.app.io import RESULTS

    starts = {k: v for k, v in ys.best_starts(RESULTS).items() if k[0] == "model1"}
    assert set(starts) == {("model1", name) for name in ys.LIMITS}
    pooled = ys.yardsticks
    out = []
    for k, workers in (("a", ys.WORKERS), ("b", 1)):
        monkeypatch.setattr(ys, "yardsticks", functools.partial(pooled, workers=workers))
        res, fig = tmp_path / k / "results", tmp_path / k / "figures"
        res.mkdir(parents=True)
        fig.mkdir()
        ys.main(seeds=[0], results=res, figures=fig, models=("model1",), starts=starts)
        out.append(
            [res / "yardsticks.csv", res / "yardsticks_limit.csv"]
            + [fig / f"{stem}.{ext}" for stem in ("yardsticks", "yardsticks_limit")
               for ext in ("png", "pdf")]
        )  # fmt: skip
    assert ys.WORKERS > 1  # the first run did use the pool
    # every number bit for bit but NMPC's CPU times (the machine's: experiments.checks.path)
    strip = [pd.read_csv(f[0], dtype=str).drop(columns=list(MACHINE)) for f in out]
    pd.testing.assert_frame_equal(strip[0], strip[1])
    first = pd.read_csv(out[0][0])
    timed = first[list(MACHINE)].notna().all(axis=1)
    assert timed.equals(first["controller"].str.startswith("nmpc"))  # the NMPC rows, each
    for a, b in zip(out[0][1:], out[1][1:], strict=True):
        assert a.read_bytes() == b.read_bytes(), f"{a.name} differs between two runs"
    df = pd.read_csv(out[0][0])
    # + nmpc_multistart and the sweep N2 = 3
    n_free = len(yr.ADAPTIVE) + len(yr.FLOORS) + 1 + 1 + len(ys.LIMITS)
    assert len(df) == len(yr.ADAPTIVE) + len(yr.FLOORS) + n_free
    assert {"nmpc_multistart", "nmpc_local_N3"} <= set(df["controller"])
    assert {"ratio_to_nmpc_local_q10", "ratio_to_optimal_q90", "ratio_to_optimal_high"} <= set(df)
    assert {"ratio_whole_to_optimal_whole", "ratio_whole_to_optimal_whole_q90"} <= set(df)
    lim = pd.read_csv(out[0][1])
    assert set(lim["controller"]) == set(ys.LIMITS)
    # per limit one best start: its starting inputs (stage 0) and the six stages
    assert lim.groupby("controller")["best"].sum().tolist() == [7, 7]


def test_figure_of_the_limit_marks_a_zero_limit() -> None:
    """Model 1's limit is zero: its panels say so instead of drawing infinite ratios."""
    from experiments.app.io import RESULTS

    y = pd.read_csv(RESULTS / "yardsticks.csv")
    fig = yf.draw_limit(y)
    notes = [t for ax in fig.axes for t in ax.texts if t.get_gid() == "zero"]
    plt.close(fig)
    assert len(notes) == 1  # model 1's noise-free panel (the noisy one is over the noise floor)


def test_one_blas_thread_sets_and_restores() -> None:
    from experiments.studies.blas import _openblas_controls

    controls = _openblas_controls()
    before = [get() for get, _ in controls]
    with ys.one_blas_thread() as n:
        assert n == len(controls)
        assert all(get() == 1 for get, _ in controls)
    assert [get() for get, _ in controls] == before


def test_nmpc_adjoint_is_the_jacobian_transposed() -> None:
    """The horizon sweep's gradient: NMPC.adjoint against jacobian()ᵀ g, bilinear model,
    N1 = 1, Nu = N2 = 20 and a held tail (Nu < N2)."""
    from nlgpc import HammersteinPlant, Tuning, run_closed_loop
    from nlgpc.controllers import NMPC

    plant = HammersteinPlant.paper("model4", noise_var=1e-3)
    for N1, N2, Nu in ((1, 20, 20), (2, 9, 4)):
        ctl = NMPC(plant.structure, Tuning(N1=N1, N2=N2, Nu=Nu, lam=0.1), (-100.0, 100.0))
        w = np.repeat([1.0, 0.0], 30)
        run_closed_loop(plant, ctl, w, rng=np.random.default_rng(0), bounds=(-100.0, 100.0),
                        theta=plant.theta)  # fmt: skip
        rng = np.random.default_rng(1)
        z, g = rng.normal(size=Nu), rng.normal(size=N2 - N1 + 1)
        ctl.predict(plant.theta, 40, z)
        J = ctl.jacobian(plant.theta, z)[N1 - 1 : N2]
        np.testing.assert_allclose(ctl.adjoint(plant.theta, z, g), J.T @ g, atol=1e-14)


def test_every_row_names_the_lambda_it_ran_with() -> None:
    """``lam`` is each row's controller.lam as run (it was once empty on most rows)."""
    from experiments.app.io import RESULTS

    y = pd.read_csv(RESULTS / "yardsticks.csv")
    assert y["lam"].notna().all()
    assert (y.loc[y["controller"] == "gpc_adaptive_lam1", "lam"] == 1.0).all()
    assert (y.loc[y["controller"] == "gpc_adaptive", "lam"] == 1e-4).all()


# --- the report's part: the limit, the horizon sweep, the CSTR by segment --------------------


def _results(tmp_path):  # type: ignore[no-untyped-def]
    import shutil

    from experiments.app.io import RESULTS

    res = tmp_path / "results"
    res.mkdir()
    for name in ("yardsticks.csv", "yardsticks_limit.csv"):
        shutil.copy(RESULTS / name, res / name)
    return res, pd.read_csv(res / "yardsticks.csv")


def test_report_states_the_limit_and_the_horizon_from_the_csv(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from experiments.report.format import fmt
    from experiments.report.yardsticks import LIMIT_ZERO, yardsticks_section

    assert LIMIT_ZERO == yl.ZERO_IAE
    res, y = _results(tmp_path)
    text = yardsticks_section(res, tmp_path, tmp_path)
    free = y[~y["noise"].astype(bool)].set_index(["model", "controller"])
    lim = free.loc[("model2", "optimal"), "median_iae_post"]
    assert f"- model2: the limit's post-start-up IAE is {fmt(lim)}" in text
    assert "model1: the limit's post-start-up IAE is" in text and "deadbeat" in text
    # put NMPC at N2 = 20 within 10 % of model 2's limit: the sentence follows
    i = y.index[(y["model"] == "model2") & (y["controller"] == "nmpc_local_N20")][0]
    y.loc[i, "median_iae_post"] = 1.05 * lim
    y.to_csv(res / "yardsticks.csv", index=False)
    text = yardsticks_section(res, tmp_path, tmp_path)
    line = next(s for s in text.splitlines() if s.startswith("- model2:"))
    assert "NMPC within 10 % of the limit from N2 = 20" in line
    assert "Solver: best start `" in line


def test_report_segment_table_of_the_cstr(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from experiments.report.yardsticks import segment_table

    _, y = _results(tmp_path)
    st = segment_table(y).set_index("controller")
    assert set(st.index) == {*yr.ADAPTIVE, *ys.LIMITS}
    assert (st.loc[ys.LIMIT, ["/ limit all", "/ limit 463 K", "/ limit 473 K"]] == 1.0).all()
    np.testing.assert_allclose(st["IAE all"], st["IAE 463 K"] + st["IAE 473 K"], rtol=1e-9)


def test_regression_reruns_each_limit_from_its_best_start_only() -> None:
    """check_results re-runs the study with each limit's committed best start alone (the
    same limit) and compares those rows of yardsticks_limit.csv; --full compares all."""
    from experiments.app.io import RESULTS
    from experiments.checks import products as cr

    starts = ys.best_starts(RESULTS)
    assert set(starts) == {(m, name) for m in ys.PRESETS for name in ys.LIMITS}
    named = {"nlgpc", "static", "rest", "nmpc", "relaxation", "best_controller"}
    assert all(
        len(v) == 1 and (v[0] in named or v[0].startswith("random")) for v in starts.values()
    )
    lim = pd.read_csv(RESULTS / "yardsticks_limit.csv")
    kept = cr._yardsticks_select(lim, cr.Context())
    assert len(kept) == len(starts) * (1 + 6) and kept["best"].all()
    assert len(cr._yardsticks_select(lim, cr.Context(full=True))) == len(lim)
    y = pd.read_csv(RESULTS / "yardsticks.csv")
    assert len(cr._yardsticks_select(y, cr.Context())) == len(y)  # the table: every row
    (product,) = [p for p in cr.PRODUCTS if p.name == "yardsticks"]
    assert product.covers("yardsticks_limit.csv") and product.covers("yardsticks.csv")
