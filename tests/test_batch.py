"""The batched engine: every member equals its single run, frozen members, bands."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.batch import bands, run_config_batch, run_experiment_batch
from experiments.build import build
from experiments.compose import compose_config
from experiments.paper import EXPERIMENTS
from nlgpc import compute_metrics
from nlgpc.batch import run_batch
from nlgpc.loop import Result

RTOL = 1e-9  # the bound: member s equals the single run with seed s
SEEDS = [0, 1, 2, 3, 4, 7]


def assert_same_run(single: Result, member: Result, *, elementwise: bool = True) -> None:
    """Every array, the stop, the reason and the counters agree (arrays to RTOL).

    ``elementwise``: each entry to RTOL of itself; otherwise to RTOL of its column's
    largest magnitude (a θ entry near zero early in a run, where P0 = 1e4 amplifies
    round-off, may differ by a little more than RTOL of itself).
    """
    assert (member.unstable, member.unstable_at, member.reason) == (
        single.unstable,
        single.unstable_at,
        single.reason,
    )
    assert member.counters == single.counters
    for name in ("t", "w", "y", "u", "x", "yhat", "theta"):
        a, b = getattr(single, name), getattr(member, name)
        assert a.shape == b.shape, name
        if elementwise or a.size == 0:
            np.testing.assert_allclose(b, a, rtol=RTOL, atol=1e-300, err_msg=name)
        else:
            scale = np.max(np.abs(a), axis=0)
            assert np.all(np.abs(b - a) <= RTOL * scale), name
    if single.dead_zone is None:
        assert member.dead_zone is None
    else:
        np.testing.assert_array_equal(member.dead_zone, single.dead_zone)
    ms, mb = compute_metrics(single), compute_metrics(member)
    assert ms.keys() == mb.keys()
    for k, v in ms.items():
        if isinstance(v, str):
            assert mb[k] == v, k
        else:
            np.testing.assert_allclose(mb[k], v, rtol=RTOL, atol=1e-12, err_msg=k)


def check_config(overrides: list[str], seeds: list[int] = SEEDS, vectorised: bool = True) -> None:
    exp = build(compose_config(overrides))
    batch = run_experiment_batch(exp, seeds)
    assert batch.vectorised == vectorised
    for i, seed in enumerate(seeds):
        exp.seed = seed
        assert_same_run(exp.run(), batch.member(i), elementwise=False)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(EXPERIMENTS))
def test_every_paper_experiment_equals_its_single_runs(name: str) -> None:
    """fig1 … fig8 (fig8 is the CSTR with RK4), model2/3_gpc_lam1, model4_gpc."""
    exp = build(compose_config([f"experiment={name}"]))
    batch = run_experiment_batch(exp, SEEDS)
    assert batch.vectorised
    for i, seed in enumerate(SEEDS):
        exp.seed = seed
        assert_same_run(exp.run(), batch.member(i))


@pytest.mark.parametrize(
    "overrides",
    [
        ["experiment=fig3", "controller.predictor=parallel"],
        ["experiment=fig7", "controller.predictor=parallel", "controller.T=[1,-0.6]"],
        ["experiment=fig3", "controller.N2=5", "controller.Nu=2", "controller.P=[1,-0.4]"],
        ["experiment=fig2", "controller.N2=6", "controller.Nu=3", "controller.lam=0.01"],
        ["experiment=fig3", "controller.future_x=zero", "controller.N2=4", "controller.Nu=2"],
        ["experiment=fig3", "estimator.regressors=incremental", "estimator.forgetting=0.98"],
        ["experiment=fig3", "estimator=fixed"],
        ["experiment=fig3", "controller.preview=false"],
        ["experiment=fig3", "controller.root_rule=newton"],
        ["experiment=fig5", "controller.root_rule=nearest"],
        ["plant=custom", "plant.A=[1,-1.2,0.35]", "plant.B=[[0.5,0.2],[0.1],[0.05]]", "plant.d=1"],
        ["plant=custom", "plant.A=[1,-1.2,0.35]", "plant.B=[[0.5,0.2]]", "plant.d=2",
         "controller=gpc", "controller.orders=plant"],
        ["experiment=fig8", "plant.noise_std=0.05", "controller.predictor=parallel"],
        ["experiment=fig8", "plant.noise_std=0.05", "estimator.dead_zone=0.0"],
        ["experiment=fig8", "plant.Ts_min=5.0", "plant.n_sub=100"],
        ["plant=model3", "plant.d=2", "controller.N1=4", "controller.N2=5"],
        ["plant=model3", "plant.d=2", "controller.N1=4", "controller.N2=5", "controller=gpc"],
        ["experiment=fig3", "controller.du_max=0.5"],
        ["experiment=model2_gpc_lam1", "controller.du_max=0.5", "controller.N2=5",
         "controller.Nu=3"],
        ["experiment=fig7", "controller.N2=5", "controller.Nu=2", "controller.du_max=1.0"],
        ["plant=custom", "plant.A=[1.0,-1.2,0.35]",
         "plant.B=[[0.03,0.02,0.01,0.005],[0.01,0.005,0.003,0.002]]"],
    ],
)  # fmt: skip
def test_variants_equal_their_single_runs(overrides: list[str]) -> None:
    """Predictor forms, horizons, P and T filters, A4, A7, A9, A14 rules, n = 3, d > 0.

    Nu > 1 and a rate limit (method §6.1) run through the single controller, member by member.
    """
    qp = any("du_max" in o or (o.startswith("controller.Nu=") and o != "controller.Nu=1")
             for o in overrides)  # fmt: skip
    check_config(overrides, seeds=[0, 3, 5], vectorised=not qp)


def test_a_plant_without_a_batched_form_runs_member_by_member() -> None:
    """A plant class of the user's own has no vectorised form: same numbers, flagged."""

    class OwnPlant:  # the Plant protocol, by delegation
        def __init__(self, inner) -> None:
            self.inner = inner
            self.envelope, self.y_rest, self.u_rest = inner.envelope, 0.0, 0.0

        def reset(self, rng):
            return self.inner.reset(rng)

        def step(self, u):
            return self.inner.step(u)

    exp = build(compose_config(["experiment=fig3"]))
    own = OwnPlant(exp.plant)
    batch = run_batch(
        own,
        exp.controller,
        exp.w,
        rngs=[np.random.default_rng(s) for s in (0, 2)],
        bounds=exp.bounds,
        estimator=exp.estimator,
        true_theta=exp.true_theta,
    )
    assert not batch.vectorised
    for i, seed in enumerate([0, 2]):
        exp.seed = seed
        assert_same_run(exp.run(), batch.member(i))


@pytest.mark.parametrize("memory", [None, 30])
def test_observer_polynomial_t_runs_vectorised(memory: int | None) -> None:
    """The finite-memory predictors with T ≠ 1 (whole-run or windowed 1/T filters)."""
    mem = "null" if memory is None else str(memory)
    for ctl in ("nlgpc", "gpc"):
        check_config(
            [
                "plant=model2",
                f"controller={ctl}",
                "controller.T=[1,-0.5]",
                f"controller.memory={mem}",
                "controller.lam=0.1",
            ],
            seeds=[0, 2],
        )


def test_unstable_members_freeze_while_the_others_go_on() -> None:
    """GPC on model 2 with λ = 1e-4 leaves the envelope (fig4), λ = 1 does not: one batch."""
    exp = build(compose_config(["experiment=fig4"]))
    lam = np.array([1e-4, 1.0, 1e-4, 1.0])
    batch = run_batch(
        exp.plant,
        exp.controller,
        exp.w,
        rngs=[np.random.default_rng(s) for s in (0, 0, 3, 3)],
        bounds=exp.bounds,
        estimator=exp.estimator,
        scaling=exp.scaling,
        u_init=exp.u_init,
        true_theta=exp.true_theta,
        lam=lam,
    )
    np.testing.assert_array_equal(batch.unstable, [True, False, True, False])
    assert np.all(np.isnan(batch.y[batch.stop[0] :, 0]))  # frozen: nothing after its stop
    assert "left the envelope" in batch.reason[0]
    for i, (name, seed) in enumerate(
        [("fig4", 0), ("model2_gpc_lam1", 0), ("fig4", 3), ("model2_gpc_lam1", 3)]
    ):
        single = build(compose_config([f"experiment={name}", f"seed={seed}"])).run()
        assert_same_run(single, batch.member(i))


def test_a_member_does_not_depend_on_the_others() -> None:
    """Seed 3 gives the same numbers alone, first or last in a batch: no cross-talk."""
    exp = build(compose_config(["experiment=fig7"]))
    alone = run_experiment_batch(exp, [3]).member(0)
    first = run_experiment_batch(exp, [3, 1, 4]).member(0)
    last = run_experiment_batch(exp, [1, 4, 5, 9, 3]).member(4)
    for r in (first, last):
        for name in ("y", "u", "x", "yhat", "theta"):
            np.testing.assert_array_equal(getattr(r, name), getattr(alone, name))


def test_batch_is_deterministic() -> None:
    cfg = compose_config(["experiment=fig8"])
    a, ma = run_config_batch(cfg, [0, 1, 2])
    b, mb = run_config_batch(cfg, [0, 1, 2])
    np.testing.assert_array_equal(a.y, b.y)
    np.testing.assert_array_equal(a.theta, b.theta)
    assert ma.equals(mb)
    assert list(ma["seed"]) == [0, 1, 2]


def test_run_config_batch_takes_n_seeds_from_the_config() -> None:
    cfg = compose_config(["experiment=fig1", "seed=5", "n_seeds=3"])
    _, metrics = run_config_batch(cfg)
    assert list(metrics["seed"]) == [5, 6, 7]
    single = build(compose_config(["experiment=fig1", "seed=6"])).run()
    assert metrics["iae"].iloc[1] == pytest.approx(compute_metrics(single)["iae"], rel=RTOL)


def test_bands_are_the_quantiles_across_seeds() -> None:
    res, _ = run_config_batch(compose_config(["experiment=fig3"]), range(9))
    q = bands(res)
    assert list(q.columns) == [
        "t",
        "w",
        "n_running",
        *[f"{v}_q{p}" for v in "yu" for p in (10, 50, 90)],
    ]
    assert len(q) == res.samples
    t = 120
    ys = res.y[t][np.isfinite(res.y[t])]
    assert q["n_running"].iloc[t] == ys.size
    np.testing.assert_allclose(
        q.loc[t, ["y_q10", "y_q50", "y_q90"]], np.quantile(ys, [0.1, 0.5, 0.9])
    )
    assert np.all(q["y_q10"] <= q["y_q50"]) and np.all(q["y_q50"] <= q["y_q90"])


def test_bands_ignore_frozen_members() -> None:
    res, _ = run_config_batch(compose_config(["experiment=fig4"]), range(3))  # all leave early
    q = bands(res)
    assert q["n_running"].iloc[-1] == 0
    assert np.isnan(q["y_q50"].iloc[-1]) and np.isfinite(q["y_q50"].iloc[0])


def test_bad_batch_arguments_fail_naming_the_argument() -> None:
    exp = build(compose_config(["experiment=fig3"]))
    kw = dict(bounds=exp.bounds, estimator=exp.estimator)
    with pytest.raises(ValueError, match=r"^rngs"):
        run_batch(exp.plant, exp.controller, exp.w, rngs=[], **kw)
    with pytest.raises(ValueError, match=r"^lam"):
        run_batch(
            exp.plant, exp.controller, exp.w, rngs=[np.random.default_rng(0)], lam=[1, 2], **kw
        )
    with pytest.raises(ValueError, match=r"^rngs"):
        run_batch(exp.plant, exp.controller, exp.w, rngs=[0], **kw)  # type: ignore[list-item]


@pytest.mark.parametrize("rule", ["gain_sign", "newton", "nearest"])
@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_batched_x_to_u_rule_equals_the_single_inverter(n: int, rule: str) -> None:
    """Each rule (A14), closed form (n <= 2) and eigenvalues (n >= 3), against Inverter.solve."""
    from nlgpc.batch.control import FALLBACK_KINDS, BatchInverter
    from nlgpc.controllers.inversion import Inverter

    rng = np.random.default_rng(n)
    S = 400
    c = rng.standard_normal((n + 1, S))
    c[1] = np.abs(c[1]) + 0.1 * (rng.uniform(size=S) < 0.8)  # mostly the right gain sign
    c[1, :20] *= -1.0  # some with the wrong sign at u = 0
    if n > 1:
        c[n, :10] = 0.0  # a vanishing leading coefficient: the single rule decides
    x = rng.uniform(-3, 3, S)
    u_prev = rng.uniform(-1.5, 1.5, S)
    single = Inverter((-2.0, 2.0), rule=rule)
    batch = BatchInverter(single, n)
    u, xr, clipped, code = batch.solve(c, x, u_prev, np.ones(S, dtype=bool))
    assert batch.n_scalar < S // 4  # most members were solved vectorised
    for i in range(S):
        r = single.solve(c[:, i].copy(), float(x[i]), float(u_prev[i]))
        assert u[i] == pytest.approx(r.u, rel=RTOL, abs=1e-12), i
        assert xr[i] == pytest.approx(r.x, rel=RTOL, abs=1e-12), i
        assert (bool(clipped[i]), code[i]) == (
            r.clipped,
            FALLBACK_KINDS.index(r.fallback) + 1 if r.fallback else 0,
        ), i


def test_cubic_plant_runs_vectorised_and_equals_its_single_runs() -> None:
    check_config(
        [
            "plant=custom",
            "plant.A=[1,0.022,-0.7991]",
            "plant.B=[[0.029,0.0269],[0.021,0.003],[0.004,0.001]]",
        ],
        seeds=[0, 3],
    )


def test_per_member_forgetting_equals_single_runs_with_that_forgetting() -> None:
    exp = build(compose_config(["experiment=fig3"]))
    batch = run_batch(
        exp.plant,
        exp.controller,
        exp.w,
        rngs=[np.random.default_rng(2), np.random.default_rng(2)],
        bounds=exp.bounds,
        estimator=exp.estimator,
        true_theta=exp.true_theta,
        forgetting=[1.0, 0.98],
    )
    for i, lf in enumerate((1.0, 0.98)):
        single = build(
            compose_config(["experiment=fig3", "seed=2", f"estimator.forgetting={lf}"])
        ).run()
        assert_same_run(single, batch.member(i))
    assert not np.array_equal(batch.theta[:, :, 0], batch.theta[:, :, 1])


def test_app_writes_one_row_per_seed_bands_and_trajectories(tmp_path) -> None:
    import pandas as pd

    from experiments.run import run

    cfg = compose_config(["experiment=fig1", "seed=2", "n_seeds=4", "all_trajectories=true"])
    row = run(cfg, tmp_path)
    metrics = pd.read_csv(tmp_path / "metrics.csv")
    assert list(metrics["seed"]) == [2, 3, 4, 5] and row["seed"] == 2
    assert len(pd.read_csv(tmp_path / "bands.csv")) == 200
    first = pd.read_csv(tmp_path / "trajectory.csv")
    single = build(compose_config(["experiment=fig1", "seed=2"])).run()
    np.testing.assert_allclose(first["y"], single.y, rtol=1e-8)  # CSV precision
    long = pd.read_csv(tmp_path / "trajectories.csv")
    assert sorted(set(long["seed"])) == [2, 3, 4, 5] and len(long) == 4 * 200
    assert (tmp_path / "config.yaml").exists()


def test_app_rejects_zero_seeds(tmp_path) -> None:
    from experiments.build import ConfigError
    from experiments.run import run

    with pytest.raises(ConfigError, match=r"^n_seeds: must be >= 1"):
        run(compose_config(["experiment=fig1", "n_seeds=0"]), tmp_path)


def test_batched_estimator_equals_the_single_one_including_rejections() -> None:
    """Applied, dead-zone, warm-up and rejected updates, counters and the first trouble."""
    from nlgpc import RLSEstimator
    from nlgpc.batch.estimation import BatchRLS

    rng = np.random.default_rng(4)
    n, S, T = 3, 6, 60
    for incremental in (False, True):
        single = [
            RLSEstimator(np.zeros(n), dead_zone=0.2, d_max=1e6, incremental=incremental)
            for _ in range(S)
        ]
        batch = BatchRLS(single[0], S)
        for t in range(T):
            phi = rng.standard_normal((n, S)) * np.where(t % 17 == 5, 1e5, 1.0)
            y = rng.standard_normal(S)
            du = rng.uniform(-1, 1, S)
            if t == 30:
                phi[0, 2] = np.nan
            status = batch.update(phi, y, du, np.ones(S, dtype=bool))
            for i in range(S):
                st = single[i].apply(phi[:, i], y[i], du[i])
                assert status[i] == st, (t, i)
        for i in range(S):
            np.testing.assert_allclose(batch.theta[:, i], single[i].theta, rtol=1e-9)
            assert batch.trouble[i] == single[i].trouble
            assert (batch.n_updates[i], batch.n_dead_zone[i], batch.n_rejected[i]) == (
                single[i].n_updates,
                single[i].n_skipped_dead_zone,
                single[i].n_rejected,
            )
        assert batch.n_rejected.sum() > 0 and batch.n_dead_zone.sum() > 0


def test_batch_rows_equal_the_single_runs_rows() -> None:
    """metrics.csv of n_seeds has, per seed, the row run_config gives that seed's run."""
    from experiments.build import run_config

    _, metrics = run_config_batch(compose_config(["experiment=fig7"]), [1, 4])
    for i, seed in enumerate([1, 4]):
        _, row = run_config(compose_config(["experiment=fig7", f"seed={seed}"]))
        got = metrics.iloc[i].to_dict()
        assert got.keys() == row.keys()
        for k, v in row.items():
            if isinstance(v, str):
                assert got[k] == v, k
            else:
                np.testing.assert_allclose(got[k], v, rtol=RTOL, atol=1e-12, err_msg=k)


@pytest.mark.parametrize(
    "overrides",
    [
        ["experiment=fig3", "plant.load_step=[60,0.2]", "plant.drift=[40,120,1.5]"],
        ["experiment=model2_gpc_lam1", "plant.load_step=[75,-0.3]"],
        ["experiment=fig7", "plant.drift=[0,150,0.5]"],
        ["experiment=fig8", "plant.Ti_step=[80,451.0]"],
        ["experiment=fig8", "plant.Ti_step=[0,460.0]", "plant.noise_std=0.1"],
    ],
)
def test_disturbed_members_equal_single_runs(overrides: list[str]) -> None:
    """Load step, B_2 drift and feed-temperature step act in the batched plants as in
    the single ones (issue 10 part 4)."""
    check_config(overrides, seeds=[0, 3, 5])


def test_disturbances_change_the_run() -> None:
    """Each disturbance moves the output after its start (so the tests above test it)."""
    for base, extra, t0 in [
        ("experiment=fig3", "plant.load_step=[60,0.2]", 60),
        ("experiment=fig3", "plant.drift=[40,120,1.5]", 41),
        ("experiment=fig8", "plant.Ti_step=[80,451.0]", 81),
    ]:
        a = build(compose_config([base])).run()
        b = build(compose_config([base, extra])).run()
        np.testing.assert_array_equal(a.y[:t0], b.y[:t0])
        assert a.y[t0] != b.y[t0]
