"""A19: the estimators started from the §8 identification (``estimator.start=identified``)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from experiments.app.build import ConfigError, build
from experiments.app.compose import compose_config
from experiments.app.io import RESULTS
from experiments.app.models import ORDER_SELECTION_STREAM, order_selection
from nlgpc.identification import fit_arx, fit_structure, identification_data
from nlgpc.structure import ModelStructure


def _data(plant, seed: int = 0):  # type: ignore[no-untyped-def]
    """The order selection's identification data, drawn again from its own stream."""
    return identification_data(plant, np.random.default_rng([seed, ORDER_SELECTION_STREAM]))


def test_fit_structure_of_a_linear_model_is_fit_arx() -> None:
    rng = np.random.default_rng(3)
    u = rng.uniform(-1, 1, 300)
    y = rng.normal(size=300)
    for nA, nB, d in ((1, 0, 0), (2, 1, 0), (3, 2, 1), (0, 2, 2)):
        s = ModelStructure(nA=nA, nB=(nB,), d=d)
        np.testing.assert_allclose(fit_structure(s, y, u), fit_arx(y, u, nA, nB, d), atol=1e-12)


@pytest.mark.parametrize("plant", ["model2", "model3", "model4"])
def test_without_noise_the_fit_of_the_true_structure_is_the_true_model(plant: str) -> None:
    exp = build(
        compose_config([f"plant={plant}", "plant.noise_var=0", "estimator.start=identified"])
    )
    assert exp.controller.structure == exp.plant.structure
    np.testing.assert_allclose(exp.estimator.theta, exp.plant.theta, rtol=1e-8, atol=1e-10)


def test_gpc_starts_from_the_order_selections_estimate() -> None:
    exp = build(compose_config(["experiment=fig4", "estimator.start=identified"]))
    (nA, nB), table = order_selection(exp.plant, 0)
    s = exp.controller.structure
    assert (s.nA, s.nB) == (nA, (nB,))
    data = _data(exp.plant)
    theta = fit_arx(data.y_id, data.u_id, nA, nB)
    np.testing.assert_allclose(exp.estimator.theta, theta, rtol=1e-12, atol=1e-15)
    # the selection's own fit of that candidate: its one-step RMS residual, as committed
    L = max(nA, 1 + nB)
    resid = (
        data.y_id[L:]
        - np.column_stack(
            [-data.y_id[L - i : -i] for i in range(1, nA + 1)]
            + [data.u_id[L - 1 - k : data.u_id.size - 1 - k] for k in range(nB + 1)]
        )
        @ theta
    )
    committed = pd.read_csv(RESULTS / "gpc_order_selection.csv")
    sel = committed[(committed["plant"] == "model2") & committed["selected"]]
    assert (int(sel["nA"].iloc[0]), int(sel["nB"].iloc[0])) == (nA, nB)
    assert float(sel["fit_rms"].iloc[0]) == pytest.approx(np.sqrt(np.mean(resid**2)), rel=1e-9)
    assert table.loc[table["selected"], "fit_rms"].iloc[0] == pytest.approx(
        float(sel["fit_rms"].iloc[0]), rel=1e-9
    )
    # the paper's start is b_0 = 1 and 1e-3: a different estimate
    paper = build(compose_config(["experiment=fig4"]))
    np.testing.assert_array_equal(paper.estimator.theta, s.initial_theta(1.0, 1e-3))


def test_nlgpc_starts_from_its_own_structure_fitted_to_the_same_data() -> None:
    exp = build(compose_config(["experiment=fig3", "estimator.start=identified"]))
    data = _data(exp.plant)
    theta = fit_structure(exp.plant.structure, data.y_id, data.u_id)
    np.testing.assert_array_equal(exp.estimator.theta, theta)
    # another order_seed is other data (a GPC key; NLGPC uses the default's data)
    gpc0 = build(compose_config(["experiment=fig4", "estimator.start=identified"]))
    gpc1 = build(
        compose_config(["experiment=fig4", "estimator.start=identified", "controller.order_seed=1"])
    )
    same = gpc0.controller.structure == gpc1.controller.structure
    assert not same or not np.allclose(gpc0.estimator.theta, gpc1.estimator.theta)


@pytest.mark.parametrize("preset", ["fig4", "fig3"])
def test_an_adaptive_run_starts_from_the_identified_estimate(preset: str) -> None:
    exp = build(compose_config([f"experiment={preset}", "estimator.start=identified", "samples=8"]))
    theta0 = exp.estimator.theta.copy()
    res = exp.run()
    # sample 0: the plant at rest, no input move yet: the dead zone skips the update
    np.testing.assert_array_equal(res.theta[0], theta0)
    assert not np.array_equal(res.theta[-1], theta0)  # and the estimator then adapts
    paper = build(compose_config([f"experiment={preset}", "samples=8"])).run()
    assert not np.allclose(paper.u[:3], res.u[:3])  # the first moves come from the start


@pytest.mark.parametrize(
    ("overrides", "needle"),
    [
        (
            ["estimator.start=identify"],
            "estimator.start: must be one of 'paper', 'identified', got 'identify'",
        ),
        (["plant=cstr", "estimator.start=identified"], "estimator.start: 'identified' needs"),
    ],
)
def test_a_bad_start_is_one_line_naming_the_key(overrides: list[str], needle: str) -> None:
    with pytest.raises(ConfigError) as err:
        build(compose_config(overrides))
    msg = str(err.value)
    assert msg.startswith(needle), msg
    assert "\n" not in msg
