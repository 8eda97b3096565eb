"""Disturbances (issue 10 part 4): plant load step, B_2 drift, CSTR feed-temperature step,
their validation, and experiments/disturbances.py."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from experiments import disturbances as ds
from experiments.build import ConfigError, build
from experiments.compose import compose_config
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


def test_scenario_rows_verdicts_follow_their_rule() -> None:
    sc = ds.SCENARIOS[0]
    rows = ds.scenario_rows(dataclasses.replace(sc, models=("model2",)), [0, 1])
    assert [r["controller"] for r in rows] == ["nlgpc", "gpc"]
    for r in rows:
        ok = r["new_unstable"] == 0 and r["median_offset_after"] <= r["threshold"]
        assert r["verdict"] == ("pass" if ok else "fail")
    assert rows[0]["claim"].startswith("C5-load") and rows[1]["claim"] == ""
