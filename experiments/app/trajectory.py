"""A run's trajectory as written to ``trajectory.csv``: every signal in plant units."""

from __future__ import annotations

from typing import Any

import pandas as pd

from nlgpc import (
    Result,
    Scaling,
)
from nlgpc.health import pole_radius_series


def trajectory_frame(result: Result, scaling: Scaling, controller: Any = None) -> pd.DataFrame:
    """``result.to_frame()`` with every signal column in plant units or named ``*_dev``,
    and ``pole_radius``: the largest closed-loop pole modulus of the loop with the frozen
    estimates θ̂(t) of ``controller`` (method §14; NaN without a controller or for NMPC).

    ``t, w, y, u`` are in plant units already; the predictions ``yhat_<i>`` are
    mapped back to plant units; ``x`` (the pseudo-input, which has no plant unit)
    becomes ``x_dev`` when the controller works in scaled units (the CSTR's
    deviation variables, A12). θ̂ columns are the parameters of the controller's
    model (in its units, see docs/data.md).
    """
    df = result.to_frame()
    if controller is None:
        df["pole_radius"] = float("nan")
    else:
        df["pole_radius"] = pole_radius_series(controller, result.theta)
    if scaling == Scaling():
        return df
    yhat = [c for c in df.columns if c.startswith("yhat_")]
    df[yhat] = df[yhat] * scaling.y_scale + scaling.y_offset
    return df.rename(columns={"x": "x_dev"})
