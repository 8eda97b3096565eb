"""C7's evidence: NLGPC's offset on each plant that is not in the paper."""

from __future__ import annotations

import pandas as pd

from ..plan import NEW_PLANTS, new_plant_key
from .common import Evaluated, Frames, Judge, cols, offset_evidence


def c7(f: Frames, j: Judge) -> Evaluated:
    ev, parts = {}, []
    for letter, (case, (text, _)) in zip("abcde", NEW_PLANTS.items(), strict=True):
        df = f[new_plant_key(case)]
        e = offset_evidence(df, j)
        e.facts["case_text"] = text
        ev[f"C7{letter}"] = e
        parts.append(cols(df).assign(case=case))
    return ev, {"c7_plants": pd.concat(parts, ignore_index=True)}
