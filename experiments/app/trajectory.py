"""A run's trajectory as written to ``trajectory.csv``: every signal in plant units."""

from __future__ import annotations

import pandas as pd

from nlgpc import (
    Result,
    Scaling,
)


def trajectory_frame(result: Result, scaling: Scaling) -> pd.DataFrame:
    """``result.to_frame()`` with every signal column in plant units or named ``*_dev``.

    ``t, w, y, u`` are in plant units already; the predictions ``yhat_<i>`` are
    mapped back to plant units; ``x`` (the pseudo-input, which has no plant unit)
    becomes ``x_dev`` when the controller works in scaled units (the CSTR's
    deviation variables, A12). θ̂ columns are the parameters of the controller's
    model (in its units, see docs/data.md).
    """
    df = result.to_frame()
    if scaling == Scaling():
        return df
    yhat = [c for c in df.columns if c.startswith("yhat_")]
    df[yhat] = df[yhat] * scaling.y_scale + scaling.y_offset
    return df.rename(columns={"x": "x_dev"})
