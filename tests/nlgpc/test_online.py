"""OnlineController: one call per sample, bit-identical to run_closed_loop (method §9)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from experiments.app.build import build, online_controller
from experiments.app.compose import compose_config
from nlgpc import (
    NMPC,
    ControllerStopped,
    HammersteinPlant,
    OnlineController,
    RLSEstimator,
    Tuning,
    run_closed_loop,
)


def drive(exp, ctl: OnlineController, samples: int | None = None):
    """Drive ``exp``'s plant with ``ctl`` as run_batch does: y(t), then u(t) held.

    Returns the inputs, θ̂ and predictions per sample, up to where the loop stopped.
    """
    plant, w = exp.plant, exp.w
    n = w.size if samples is None else samples
    N2 = exp.controller.tuning.N2
    y = plant.reset(np.random.default_rng(exp.seed))
    U, TH = [], []
    for t in range(n):
        if t:
            try:
                y = plant.step(U[-1])
            except ValueError:
                break
        preview = w[np.minimum(np.arange(t + 1, t + N2 + 1), w.size - 1)]
        try:
            U.append(ctl.step(y, w[t], preview))
        except (ValueError, ControllerStopped):
            break
        TH.append(ctl.theta)
    return np.array(U), np.array(TH)


def _same(res, U, TH) -> None:
    n = len(res.u)
    assert len(U) >= n  # a stop for controller trouble still returns its sample's input
    np.testing.assert_array_equal(U[:n], res.u)  # bit for bit
    np.testing.assert_array_equal(TH[:n], res.theta)


PAPER = [f"fig{i}" for i in range(1, 9)]


@pytest.mark.parametrize("name", PAPER)
def test_online_is_bit_identical_to_the_batch_loop_on_every_paper_experiment(name):
    exp = build(compose_config([f"experiment={name}"]))
    res = exp.run()
    U, TH = drive(exp, online_controller(exp))
    _same(res, U, TH)


@pytest.mark.parametrize(
    "overrides",
    [
        ["experiment=model4_gpc"],  # GPC on model 4 (the paper's table, no figure)
        ["plant=cstr", "controller=gpc", "samples=150"],  # GPC on the CSTR, deviation units
        ["plant=cstr", "controller=nlgpc", "estimator.start=paper", "controller.Nu=2",
         "controller.N2=5", "controller.P=[1,-0.5]", "controller.T=[1,-0.3]", "samples=150"],
    ],
)  # fmt: skip
def test_online_is_bit_identical_for_the_other_controller_and_tunings(overrides):
    exp = build(compose_config(overrides))
    U, TH = drive(exp, online_controller(exp))
    _same(exp.run(), U, TH)


@pytest.mark.parametrize("plant", ["model1", "model2", "model3", "model4"])
def test_online_nmpc_is_bit_identical_to_the_batch_loop(plant):
    cfg = compose_config([f"plant={plant}", "controller=nmpc", "estimator=fixed", "samples=60"])
    exp = build(cfg)
    U, TH = drive(exp, online_controller(exp))
    _same(exp.run(), U, TH)


def test_online_adaptive_nmpc_of_the_library_is_bit_identical():
    """NMPC with an estimator (the one-loop controller path with RLS) through the library."""
    plant = HammersteinPlant.paper("model2", samples=61)
    s = plant.structure
    nmpc = NMPC(s, Tuning(), (-100.0, 100.0))
    est = RLSEstimator(s.initial_theta())
    w = np.repeat([1.0, 3.0, 2.0], 20)
    res = run_closed_loop(
        plant, nmpc, w, rng=np.random.default_rng(4), bounds=(-100, 100), estimator=est
    )
    ctl = OnlineController(nmpc, bounds=(-100, 100), estimator=est, y_init=plant.y_rest)
    y = plant.reset(np.random.default_rng(4))
    U = []
    for t in range(w.size):
        if t:
            y = plant.step(U[-1])
        U.append(ctl.step(y, w[t], w[np.minimum(np.arange(t + 1, t + 4), w.size - 1)]))
    np.testing.assert_array_equal(U, res.u)


def _fig3(capacity: int = 1024):
    exp = build(compose_config(["experiment=fig3", "samples=120"]))
    ctl = online_controller(exp)
    ctl._capacity0 = capacity
    ctl.reset()
    return exp, ctl


def test_buffers_grow_without_changing_the_numbers():
    exp, small = _fig3(capacity=7)  # doubled by replay at samples 7, 14, 28, 56, 112
    U, _ = drive(exp, small)
    exp, big = _fig3()
    U2, _ = drive(exp, big)
    np.testing.assert_array_equal(U, U2)
    assert small._capacity == 224


def test_state_round_trips_through_json_and_goes_on_identically(tmp_path):
    exp, ctl = _fig3()
    plant, w = exp.plant, exp.w
    y = plant.reset(np.random.default_rng(exp.seed))
    for t in range(60):
        if t:
            y = plant.step(ctl.u)
        ctl.step(y, w[t])
    path = tmp_path / "ctl.json"
    ctl.save(path)
    saved = json.loads(path.read_text())
    assert saved["t"] == 60 and saved["counters"] == ctl.counters
    np.testing.assert_array_equal(saved["theta"], ctl.theta)
    P = np.array(saved["U"]) * np.array(saved["D"]) @ np.array(saved["U"]).T
    np.testing.assert_allclose(P, ctl.covariance, rtol=1e-12)
    with pytest.warns(DeprecationWarning, match="use OnlineController.covariance"):
        assert np.array_equal(ctl.P, ctl.covariance)  # the documented old name still works
    back = OnlineController.load(path, exp.controller, **_kwargs(exp))
    assert back.t == 60 and back.counters == ctl.counters
    np.testing.assert_array_equal(back.theta, ctl.theta)
    for t in range(60, 120):
        y = plant.step(ctl.u)
        assert back.step(y, w[t]) == ctl.step(y, w[t])


def _kwargs(exp):
    return {
        "bounds": exp.bounds,
        "estimator": exp.estimator,
        "scaling": exp.scaling,
        "u_init": exp.u_init,
        "y_init": getattr(exp.plant, "y_rest", None),
        "envelope": tuple(exp.plant.envelope),
    }


def test_from_state_with_other_arguments_is_refused():
    exp, ctl = _fig3()
    ctl.step(1.0, 1.0)
    ctl.step(1.2, 1.0)
    other = dict(_kwargs(exp), estimator=RLSEstimator(exp.estimator._theta0, P0=1.0))
    with pytest.raises(ValueError, match="state: replaying its log"):
        OnlineController.from_state(ctl.state(), exp.controller, **other)
    with pytest.raises(ValueError, match="state: must be a dict"):
        OnlineController.from_state({"t": 0}, exp.controller, **_kwargs(exp))


def test_reset_returns_to_the_start():
    exp, ctl = _fig3()
    u0 = ctl.step(1.0, 2.0)
    ctl.step(1.5, 2.0)
    ctl.reset()
    assert ctl.t == 0 and ctl.counters["updates"] == 0
    np.testing.assert_array_equal(ctl.theta, exp.estimator._theta0)
    assert ctl.step(1.0, 2.0) == u0


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((float("nan"), 1.0), "y: must be a finite number"),
        (("a", 1.0), "y: must be a finite number"),
        ((1.0, float("inf")), "w: must be a finite number"),
        ((1.0, 1e9), "w: 1e\\+09 is outside the envelope"),
        ((1e9, 1.0), "y: 1e\\+09 is outside the envelope"),
        ((1.0, 1.0, [1.0]), "preview: must be the 3 setpoints"),
        ((1.0, 1.0, [1.0, 2.0, float("nan")]), "preview: must be a finite number"),
    ],
)
def test_bad_input_is_refused_and_the_state_is_unchanged(args, match):
    _, ctl = _fig3()
    ctl.step(1.0, 2.0)
    before = ctl.state()
    with pytest.raises(ValueError, match=match):
        ctl.step(*args)
    assert ctl.state() == before
    assert ctl.t == 1


def test_constructor_refuses_bad_arguments():
    exp = build(compose_config(["experiment=fig3"]))
    with pytest.raises(ValueError, match="estimator: give exactly one"):
        OnlineController(exp.controller, bounds=exp.bounds)
    with pytest.raises(ValueError, match="bounds: must be the controller's input bounds"):
        OnlineController(exp.controller, bounds=(0.0, 1.0), estimator=exp.estimator)
    with pytest.raises(ValueError, match="envelope: must be"):
        OnlineController(
            exp.controller, bounds=exp.bounds, estimator=exp.estimator, envelope=(1.0, 0.0)
        )
    with pytest.raises(ValueError, match="u_init: must be a finite number"):
        OnlineController(
            exp.controller, bounds=exp.bounds, estimator=exp.estimator, u_init=float("nan")
        )


def test_controller_trouble_stops_until_reset():
    """A θ̂ that makes the cost non-finite stops the loop: ControllerStopped, then refused."""
    exp = build(compose_config(["plant=model2", "controller=nlgpc", "estimator=fixed"]))
    theta = np.full_like(exp.theta, 1e300)
    ctl = OnlineController(exp.controller, bounds=exp.bounds, theta=theta)
    with pytest.raises(ControllerStopped, match="sample 0"):
        ctl.step(1.0, 1.0)
    with pytest.raises(ControllerStopped, match="call reset"):
        ctl.step(1.0, 1.0)
    ctl.reset()
    assert ctl.t == 0 and not ctl.stopped


def test_the_online_example_runs_and_holds_its_setpoints(capsys):
    """examples/online_loop.py: a user's tank, identified start, save/restore mid-run."""
    import runpy
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "online_loop.py"
    out = runpy.run_path(str(path), run_name="example")["main"]()
    assert out["max_offset"] < 0.02 and out["updates"] > 200
    assert "saved and restored at t = 150: 150 samples" in capsys.readouterr().out
