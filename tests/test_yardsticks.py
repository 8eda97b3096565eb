"""experiments/yardsticks.py: the floors and the ratios to them."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from experiments import yardsticks as ys
from experiments.build import run_config
from experiments.compose import compose_config
from experiments.post import t_post


def test_rows_and_ratios_noise_free_model1() -> None:
    rows = pd.DataFrame(ys.model_rows("model1", False, [0])).set_index("controller")
    assert set(rows.index) == {"nlgpc_adaptive", "gpc_adaptive", "nlgpc_fixed", "nmpc"}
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


def test_unstable_controller_has_an_infinite_ratio() -> None:
    rows = pd.DataFrame(ys.model_rows("model2", False, [0])).set_index("controller")
    assert rows.loc["gpc_adaptive", "unstable_frac"] == 1.0  # Table 1's λ leaves the envelope
    assert math.isinf(rows.loc["gpc_adaptive", "ratio_to_nmpc"])
