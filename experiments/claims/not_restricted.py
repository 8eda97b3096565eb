"""C7, the algorithm is not restricted to a particular order of dynamics or nonlinearity.

To test the statement, this replication runs NLGPC on five plants that are not in the
paper (:data:`experiments.claims.plan.NEW_PLANTS`): a third-order A with a quadratic
input, a cubic input nonlinearity, model 2 with dead time d = 1, model 3 with d = 2, and
nB = 3 on both input powers, each with the controller structure of the plant. Rows
C7a–C7e judge NLGPC's offset on each (as C4a does on model 4); their evidence is
:func:`c7`.
"""

from __future__ import annotations

import pandas as pd

from .evidence import Evaluated, Frames, Judge, cols, offset_evidence
from .plan import NEW_PLANTS, new_plant_key
from .spec import OFFSET_REASON, Row, offset_row
from .statements import Q_C7

ROWS: tuple[Row, ...] = (
    *(
        offset_row(
            f"C7{letter}",
            "C7",
            "Not restricted to an order or nonlinearity: {case_text}",
            Q_C7,
            "the new plant × seeds (controller structure = the plant's)",
            OFFSET_REASON[:-2] + ", max |u| {median_max_abs_u:.3g}).",
        )
        for letter in "abcde"
    ),
)


def c7(f: Frames, j: Judge) -> Evaluated:
    ev, parts = {}, []
    for letter, (case, (text, _)) in zip("abcde", NEW_PLANTS.items(), strict=True):
        df = f[new_plant_key(case)]
        e = offset_evidence(df, j)
        e.facts["case_text"] = text
        ev[f"C7{letter}"] = e
        parts.append(cols(df).assign(case=case))
    return ev, {"c7_plants": pd.concat(parts, ignore_index=True)}
