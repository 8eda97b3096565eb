"""The closed loop over S members: members independent of each other, frozen members,
per-member tunings and hooks, bands.

There is one loop: a single run is the batch of one (:func:`nlgpc.run_closed_loop`), so
"a member equals its single run" is "a member does not depend on the other members".
"""

from __future__ import annotations

import numpy as np
import pytest

from experiments.app.batch import bands, run_config_batch, run_experiment_batch
from experiments.app.build import build
from experiments.app.compose import compose_config
from nlgpc import compute_metrics, run_batch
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


INDEPENDENCE = [
    ["experiment=fig7"],  # NLGPC, bilinear model 4
    ["experiment=model2_gpc_lam1"],  # GPC
    ["experiment=fig8"],  # the CSTR: RK4 on one member (a number) or on many (arrays)
    ["experiment=fig8", "plant.Ti_step=[80,451.0]", "plant.noise_std=0.1"],
    ["experiment=fig3", "plant.load_step=[60,0.2]", "plant.drift=[40,120,1.5]"],
    ["experiment=fig3", "controller.predictor=parallel", "controller.T=[1,-0.6]"],
    ["experiment=fig3", "controller.N2=5", "controller.Nu=2", "controller.du_max=0.5"],
    ["experiment=model2_gpc_lam1", "controller.du_max=0.5", "controller.N2=5", "controller.Nu=3"],
    ["experiment=fig5", "controller.root_rule=nearest"],
    ["plant=custom", "plant.A=[1,0.022,-0.7991]",
     "plant.B=[[0.029,0.0269],[0.021,0.003],[0.004,0.001]]"],  # n = 3: eigenvalue roots
    # one copy per member; 100 samples (two setpoint periods, not four): NMPC is the dearest
    ["plant=model2", "controller=nmpc", "estimator=fixed", "samples=100"],
]  # fmt: skip


@pytest.mark.parametrize("overrides", INDEPENDENCE, ids=lambda o: " ".join(o[1:]) or o[0])
def test_a_member_does_not_depend_on_the_others(overrides: list[str]) -> None:
    """Seed 3 gives the same numbers alone (the single run), first or last in a batch:
    no cross-talk, whatever the members' own paths (a box or QP solve, a fallback, a stop).
    """
    exp = build(compose_config(overrides))
    exp.seed = 3
    alone = exp.run()
    first = run_experiment_batch(exp, [3, 1, 4]).member(0)
    last = run_experiment_batch(exp, [1, 4, 5, 9, 3]).member(4)
    for r in (first, last):
        assert (r.unstable_at, r.reason, r.counters) == (
            alone.unstable_at,
            alone.reason,
            alone.counters,
        )
        for name in ("y", "u", "x", "yhat", "theta"):
            np.testing.assert_array_equal(getattr(r, name), getattr(alone, name), err_msg=name)


def test_a_plant_without_a_batched_form_runs_member_by_member() -> None:
    """A plant class of the user's own runs one copy per member (the per-member hook):
    the numbers of the package's plant, which advances every member at once."""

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
    for i, seed in enumerate([0, 2]):
        exp.seed = seed
        assert_same_run(exp.run(), batch.member(i))


def test_a_controller_and_an_estimator_of_ones_own_run_one_copy_per_member() -> None:
    """One-loop objects (reset/step, start/observe) by delegation: each member drives its
    own copy on its own signals, and the numbers are those of the package's objects; a
    per-member weight λ needs a vectorised controller."""
    from nlgpc import History, StepRecord

    exp = build(compose_config(["experiment=fig3"]))

    class OwnController:  # NLGPC behind the one-loop protocol, a batch of one per copy
        def __init__(self, inner) -> None:
            self.inner = inner
            self.structure, self.tuning = inner.structure, inner.tuning
            self.pad_needed, self.bounds = inner.pad_needed, inner.bounds

        def reset(self, history: History) -> None:
            self.h = history
            self.inner.start(history.y[:, None], history.u[:, None])

        def step(self, t, theta, w) -> StepRecord:
            d = self.inner.step(t, theta[:, None], w, np.ones(1, dtype=bool))
            return StepRecord(
                float(d.u[0]), float(d.model_input[0]), d.yhat[:, 0], bool(d.clipped[0])
            )

    class OwnEstimator:  # the RLS estimator behind the one-loop protocol
        def __init__(self, inner) -> None:
            self.inner = inner

        theta = property(lambda self: self.inner.theta)
        trouble = property(lambda self: self.inner.trouble)

        def start(self, structure) -> None:
            self.inner.start(structure)

        def observe(self, y, u, k):
            return self.inner.observe(y, u, k)

    seeds = (0, 2, 5)
    rngs = [np.random.default_rng(s) for s in seeds]
    own = run_batch(
        exp.plant, OwnController(exp.controller), exp.w, rngs=rngs, bounds=exp.bounds,
        estimator=OwnEstimator(exp.estimator), true_theta=exp.true_theta,
    )  # fmt: skip
    ref = run_experiment_batch(exp, seeds)
    for i in range(len(seeds)):
        a, b = own.member(i), ref.member(i)
        assert a.counters == b.counters
        for name in ("y", "u", "x", "yhat", "theta"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    with pytest.raises(ValueError, match=r"^lam: per-member weights need NLGPC or GPC"):
        run_batch(
            exp.plant, OwnController(exp.controller), exp.w, rngs=rngs, bounds=exp.bounds,
            estimator=exp.estimator, lam=[1e-4, 1e-3, 1e-2],
        )  # fmt: skip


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

    from experiments.app.run import run

    cfg = compose_config(["experiment=fig1", "seed=2", "n_seeds=4", "all_trajectories=true"])
    row = run(cfg, tmp_path)
    metrics = pd.read_csv(tmp_path / "metrics.csv")
    assert list(metrics["seed"]) == [2, 3, 4, 5] and row["seed"] == 2
    assert row["iae"] == pytest.approx(metrics["iae"].median(), rel=1e-9)  # as its line shows
    assert len(pd.read_csv(tmp_path / "bands.csv")) == 200
    first = pd.read_csv(tmp_path / "trajectory.csv")
    single = build(compose_config(["experiment=fig1", "seed=2"])).run()
    np.testing.assert_allclose(first["y"], single.y, rtol=1e-8)  # CSV precision
    long = pd.read_csv(tmp_path / "trajectories.csv")
    assert sorted(set(long["seed"])) == [2, 3, 4, 5] and len(long) == 4 * 200
    assert (tmp_path / "config.yaml").exists()


def test_app_rejects_zero_seeds(tmp_path) -> None:
    from experiments.app.build import ConfigError
    from experiments.app.run import run

    with pytest.raises(ConfigError, match=r"^n_seeds: must be >= 1"):
        run(compose_config(["experiment=fig1", "n_seeds=0"]), tmp_path)


def test_batch_rows_equal_the_single_runs_rows() -> None:
    """metrics.csv of n_seeds has, per seed, the row run_config gives that seed's run."""
    from experiments.app.build import run_config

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
