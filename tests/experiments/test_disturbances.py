"""Disturbances (issue 10 part 4): plant load step, B_2 drift, CSTR feed-temperature step,
their validation, and experiments/studies/disturbances.py."""

from __future__ import annotations

import dataclasses
import types

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from experiments.app.build import ConfigError, build
from experiments.app.compose import compose_config
from experiments.studies import disturbances as ds
from nlgpc import CSTRParams, CSTRPlant, HammersteinPlant
from nlgpc.plants.cstr import rk4_step
from nlgpc.plants.hammerstein import drift_gain


def _open_loop(plant, u: float, n: int) -> np.ndarray:  # type: ignore[no-untyped-def]
    y = [plant.reset(np.random.default_rng(0))]
    y += [plant.step(u) for _ in range(n - 1)]
    return np.array(y)


def test_load_step_and_drift_by_hand() -> None:
    """y(t) = 0.5 y(t−1) + u(t−1) + g(t) u²(t−1) (+ 0.3 on the output from t = 4),
    with g ramping 1 → 3 over t = 2 … 6, computed here sample by sample."""
    plant = HammersteinPlant(
        [1.0, -0.5], [[1.0], [1.0]], noise_var=0.0, load_step=[4, 0.3], drift=[2, 6, 3.0]
    )
    y = _open_loop(plant, 1.0, 10)
    g = [1.0, 1.0, 1.0, 1.5, 2.0, 2.5, 3.0, 3.0, 3.0, 3.0]
    want, yp = [0.0], 0.0
    for t in range(1, 10):
        yp = 0.5 * yp + 1.0 + g[t]
        want.append(yp + (0.3 if t >= 4 else 0.0))
    np.testing.assert_allclose(y, want, rtol=1e-14)
    assert [drift_gain(t, (2, 6, 3.0)) for t in range(10)] == g


def test_ti_step_by_hand() -> None:
    p = CSTRParams()
    plant = CSTRPlant(p, To0=473.0, Ti_step=[2, 458.0])
    Fi = plant.initial_input
    y = _open_loop(plant, Fi, 5)
    np.testing.assert_allclose(y[:3], 473.0, rtol=1e-12)  # steady until the step acts
    T, p2 = 473.0, dataclasses.replace(p, Ti=458.0)
    for _ in range(plant.n_sub):
        T = rk4_step(T, Fi, plant.Ts_min / 60.0 / plant.n_sub, p2)
    assert y[3] == pytest.approx(T, rel=1e-12) and y[3] > 473.0  # a hotter feed heats it


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["plant=model2", "plant.load_step=[1.5,0.2]"], "plant.load_step"),
        (["plant=model2", "plant.load_step=[10]"], "plant.load_step"),
        (["plant=model1", "plant.drift=[0,10,2.0]"], "plant.drift"),
        (["plant=model2", "plant.drift=[10,5,2.0]"], "plant.drift"),
        (["plant=cstr", "plant.Ti_step=[10,-3.0]"], "plant.Ti_step"),
    ],
)
def test_bad_disturbances_fail_naming_the_key(overrides: list[str], key: str) -> None:
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        build(compose_config(overrides))


def test_gpc_order_selection_ignores_the_disturbance() -> None:
    """A15: the orders are identified offline on the undisturbed plant."""
    a = build(compose_config(["plant=model2", "controller=gpc"])).controller.structure
    b = build(
        compose_config(["plant=model2", "controller=gpc", "plant.load_step=[0,5.0]"])
    ).controller.structure
    assert a == b


def test_scenario_rows_carry_numbers_and_the_floor_but_no_verdict() -> None:
    """The verdicts are the claims table's (one per row): the study gives medians only."""
    sc = ds.SCENARIOS[0]
    rows = ds.scenario_rows(dataclasses.replace(sc, models=("model2",)), [0, 1])
    assert [r["controller"] for r in rows] == ["nlgpc", "gpc"]
    for r in rows:
        assert "verdict" not in r and "claim" not in r
        # model 2 after +0.2: no input brings y below ≈ 0.054, so w = 0 is out of reach
        assert r["floor_after"] == pytest.approx(0.054, abs=1e-3)


def test_disturbance_span_of_every_scenario() -> None:
    spans = {sc.name: ds.disturbance_span(sc) for sc in ds.SCENARIOS}
    assert spans == {
        "load_step": (125, 125),
        "drift_up": (50, 200),
        "drift_down": (50, 200),
        "Ti_step": (125, 125),
    }
    with pytest.raises(ValueError, match="no disturbance"):
        ds.disturbance_span(dataclasses.replace(ds.SCENARIOS[0], overrides=("seed=1",)))


def test_output_bands_over_the_members_still_running() -> None:
    y = np.array([[0.0, 1.0, 2.0], [1.0, 3.0, np.nan], [np.nan, np.nan, np.nan]])
    res = types.SimpleNamespace(y=y, w=np.array([1.0, 1.0, 0.0]), samples=3)
    b = ds.output_bands(res)  # type: ignore[arg-type]
    assert b["running"].tolist() == [3, 2, 0]
    np.testing.assert_allclose(b["y_q50"][:2], [1.0, 2.0])
    np.testing.assert_allclose(b["y_q10"][:2], [0.2, 1.2])
    np.testing.assert_allclose(b["y_q90"][:2], [1.8, 2.8])
    assert b.loc[2, ["y_q10", "y_q50", "y_q90"]].isna().all()  # nobody left: no band
    assert b["w"].tolist() == [1.0, 1.0, 0.0]


ONE = dataclasses.replace(ds.SCENARIOS[0], models=("model2",))


def test_rows_and_figure_data_come_from_one_set_of_batches(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    calls: list[list[str]] = []
    real = ds._run

    def counted(overrides, seeds):  # type: ignore[no-untyped-def]
        calls.append(list(overrides))
        return real(overrides, seeds)

    monkeypatch.setattr(ds, "_run", counted)
    rows, bands = ds.run_all([0, 1], [ONE])
    assert len(calls) == 4  # NLGPC and GPC, each with and without the load step, once
    assert len({tuple(c) for c in calls}) == 4
    assert rows["controller"].tolist() == ["nlgpc", "gpc"]
    assert len(bands) == 2 * ONE.samples
    # the band is the disturbed batch's: the median y over the two seeds, sample by sample
    dist, tau = real([*ds.base_overrides("model2", "nlgpc", ONE.samples), *ONE.overrides], [0, 1])
    nl = bands[bands["controller"] == "nlgpc"]
    np.testing.assert_allclose(nl["y_q50"], np.median(dist.y, axis=1), rtol=1e-12)
    assert (nl["threshold"] == tau).all() and rows.loc[0, "threshold"] == tau


def test_figure_titles_carry_the_medians_and_the_floor() -> None:
    t = np.arange(ONE.samples)
    w = np.where((t // 50) % 2 == 0, 1.0, 0.0)
    bands = pd.concat(
        [
            pd.DataFrame(
                {
                    "scenario": ONE.name,
                    "model": "model2",
                    "controller": c,
                    "t": t,
                    "w": w,
                    "y_q10": w - 0.1,
                    "y_q50": w,
                    "y_q90": w + 0.1,
                    "running": 2,
                    "threshold": 0.05,
                }
            )
            for c in ds.CONTROLLERS
        ]
    )
    rows = pd.DataFrame(
        {"scenario": ONE.name, "model": "model2", "controller": list(ds.CONTROLLERS),
         "median_offset_after": [0.123, 0.0456], "floor_after": 0.054, "seeds": 2}
    )  # fmt: skip
    fig = ds.draw(bands, rows, [ONE])
    title = fig.axes[0].get_title()
    assert "NLGPC 0.123" in title and "GPC 0.0456" in title and "τ = 0.05" in title
    assert "floor 0.054" in title and "fail" not in title and "pass" not in title
    labels = fig.axes[0].get_legend_handles_labels()[1]
    plt.close(fig)
    assert {"step", "after: w ± τ", "setpoint w"} <= set(labels)


@pytest.mark.slow
def test_main_writes_the_same_files_twice(tmp_path) -> None:  # type: ignore[no-untyped-def]
    drift = dataclasses.replace(ds.SCENARIOS[1], models=("model3",))
    out = []
    for k in ("a", "b"):
        res, fig = tmp_path / k / "results", tmp_path / k / "figures"
        res.mkdir(parents=True)
        fig.mkdir()
        ds.main(seeds=[0, 1], results=res, figures=fig, scenarios=[ONE, drift])
        out.append([res / "disturbances.csv", fig / "disturbances.png", fig / "disturbances.pdf"])
    for a, b in zip(*out, strict=True):
        assert a.read_bytes() == b.read_bytes(), f"{a.name} differs between two runs"
    assert out[0][1].read_bytes().startswith(b"\x89PNG\r\n\x1a\n")
