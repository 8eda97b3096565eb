"""experiments/yardsticks.py: the floors, the paired ratios and their spread, the figure."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from experiments import yardsticks as ys
from experiments.build import run_config
from experiments.claims.rows import quantile
from experiments.compose import compose_config
from experiments.post import t_post


def test_rows_and_ratios_noise_free_model1() -> None:
    rows = pd.DataFrame(ys.model_rows("model1", False, [0])).set_index("controller")
    assert set(rows.index) == {*ys.ADAPTIVE, *ys.FLOORS}
    assert rows.loc["nmpc", "ratio_to_nmpc"] == 1.0
    assert rows.loc["nlgpc_fixed", "ratio_to_nlgpc_fixed"] == 1.0
    # the floor's IAE is the single run's, computed here from its trajectory
    res, _ = run_config(
        compose_config(
            ["plant=model1", "controller=nmpc", "estimator=fixed", "plant.noise_var=0.0"]
        )
    )
    iae = float(np.abs(res.w - res.y)[t_post(res.schedule) :].sum())
    assert rows.loc["nmpc", "median_iae_post"] == pytest.approx(iae, rel=1e-12)
    want = rows.loc["nlgpc_adaptive", "median_iae_post"] / iae
    assert rows.loc["nlgpc_adaptive", "ratio_to_nmpc"] == pytest.approx(want, rel=1e-12)
    # one seed: the spread is the median itself
    assert (
        rows.loc["nlgpc_adaptive", "ratio_to_nmpc_q10"]
        == rows.loc["nlgpc_adaptive", "ratio_to_nmpc"]
    )


def test_unstable_controller_has_an_infinite_ratio_and_lam1_does_not() -> None:
    rows = pd.DataFrame(ys.model_rows("model2", False, [0])).set_index("controller")
    assert rows.loc["gpc_adaptive", "unstable_frac"] == 1.0  # Table 1's λ leaves the envelope
    assert math.isinf(rows.loc["gpc_adaptive", "ratio_to_nmpc"])
    assert rows.loc["gpc_adaptive_lam1", "unstable_frac"] == 0.0  # λ = 1 stays inside
    assert rows.loc["gpc_adaptive_lam1", "lam"] == ys.GPC_LAM1
    # λ = 1 is a different run from Table 1's GPC and from NLGPC
    assert 1.0 < rows.loc["gpc_adaptive_lam1", "ratio_to_nmpc"] < math.inf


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


@pytest.fixture
def fake(monkeypatch: pytest.MonkeyPatch) -> pd.DataFrame:
    """model_rows on model1 with :data:`IAE` in place of the runs (no simulation)."""

    def _iae(overrides, seeds):  # type: ignore[no-untyped-def]
        v = IAE[_which(list(overrides))][: len(seeds)]
        df = pd.DataFrame({"iae_post": v, "offset_post": [0.0] * len(v), "unstable": np.isinf(v)})
        df.attrs["lam"] = 1.0 if _which(list(overrides)) == "gpc_adaptive_lam1" else 1e-4
        return df

    monkeypatch.setattr(ys, "_iae", _iae)
    return pd.DataFrame(ys.model_rows("model1", True, range(4))).set_index("controller")


def test_ratios_are_paired_per_seed_with_their_spread(fake: pd.DataFrame) -> None:
    r = fake.loc["nlgpc_adaptive"]
    # per seed 2/4, 4/1, 6/3, 8/2: median 3, where the ratio of the medians would be 5/2.5 = 2
    assert r["ratio_to_nlgpc_fixed"] == 3.0
    assert r["ratio_to_nlgpc_fixed_q10"] == pytest.approx(quantile([0.5, 4, 2, 4], 0.1))
    assert r["ratio_to_nlgpc_fixed_q90"] == 4.0
    assert r["ratio_to_nmpc"] == 5.0  # median of 2, 4, 6, 8
    assert r["ratio_to_nmpc_q10"] == pytest.approx(2 + 0.1 * 3 * 2)
    assert r["ratio_to_nmpc_q90"] == pytest.approx(2 + 0.9 * 3 * 2)
    g = fake.loc["gpc_adaptive"]  # three seeds unstable: median and q90 inf, q10 finite
    assert math.isinf(g["ratio_to_nmpc"]) and math.isinf(g["ratio_to_nmpc_q90"])
    assert g["unstable_frac"] == 0.75
    lam1 = fake.loc["gpc_adaptive_lam1"]  # one seed of four unstable: the median stays finite
    assert lam1["ratio_to_nmpc"] == 3.0 and math.isinf(lam1["ratio_to_nmpc_q90"])


def test_figure_data_labels_an_infinite_median_unstable(fake: pd.DataFrame) -> None:
    data = ys.plot_data(fake.reset_index())
    assert set(data["controller"]) == set(ys.ADAPTIVE)  # the floors are not drawn over themselves
    assert len(data) == len(ys.ADAPTIVE) * len(ys.FLOORS)
    lab = data.set_index(["controller", "floor"])["label"]
    assert (lab.loc["gpc_adaptive"] == ys.UNSTABLE).all()
    assert (lab.loc[["nlgpc_adaptive", "gpc_adaptive_lam1"]] == "").all()
    fig = ys.draw(fake.reset_index())
    marks = [t for ax in fig.axes for t in ax.texts if t.get_gid() == "unstable"]
    plt.close(fig)
    assert len(marks) == (data["label"] == ys.UNSTABLE).sum()
    assert all(t.get_text().startswith(ys.UNSTABLE) and "75%" in t.get_text() for t in marks)


@pytest.mark.slow
def test_main_writes_the_same_files_twice(tmp_path) -> None:  # type: ignore[no-untyped-def]
    out = []
    for k in ("a", "b"):
        res, fig = tmp_path / k / "results", tmp_path / k / "figures"
        res.mkdir(parents=True)
        fig.mkdir()
        ys.main(seeds=[0, 1], results=res, figures=fig, models=("model2",))
        out.append([res / "yardsticks.csv", fig / "yardsticks.png", fig / "yardsticks.pdf"])
    for a, b in zip(*out, strict=True):
        assert a.read_bytes() == b.read_bytes(), f"{a.name} differs between two runs"
    df = pd.read_csv(out[0][0])
    assert len(df) == 2 * (len(ys.ADAPTIVE) + len(ys.FLOORS))
    assert {"ratio_to_nmpc_q10", "ratio_to_nmpc_q90", "ratio_to_nlgpc_fixed_q90"} <= set(df)


def test_every_row_names_the_lambda_it_ran_with() -> None:
    """``lam`` is each row's controller.lam as run (it was once empty on most rows)."""
    from experiments.io import RESULTS

    y = pd.read_csv(RESULTS / "yardsticks.csv")
    assert y["lam"].notna().all()
    assert (y.loc[y["controller"] == "gpc_adaptive_lam1", "lam"] == 1.0).all()
    assert (y.loc[y["controller"] == "gpc_adaptive", "lam"] == 1e-4).all()
