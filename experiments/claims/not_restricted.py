"""C7, the algorithm is not restricted to a particular order of dynamics or nonlinearity.

To test the statement, this replication runs NLGPC on five plants that are not in the
paper (:data:`NEW_PLANTS`): a third-order A with a quadratic
input, a cubic input nonlinearity, model 2 with dead time d = 1, model 3 with d = 2, and
nB = 3 on both input powers, each with the controller structure of the plant. Rows
C7a–C7e judge NLGPC's offset on each (as C4a does on model 4); their evidence is
:func:`c7`.
"""

from __future__ import annotations

import pandas as pd

from .evidence import Evaluated, Frames, Judge, cols, offset_evidence
from .keys import RunKey, Settings
from .spec import OFFSET_REASON, Claim, Row, offset_row

Q_C7 = (
    "In developing this algorithm, the process dynamics are not restricted to a particular "
    "order, as is the case with the current nonlinear adaptive algorithms."
)

# C7: plants that are not in the paper. With dead time d the horizons of Table 1 are shifted
# by d (N1 = d + 2, N2 = d + 3), so the cost looks at the same part of the response as
# Table 1 does for d = 0 (the text's rule N1 = d + 1, A16, shifted like Table 1's N1 = 2).
# Setpoints stay 0 ↔ 1: each plant reaches y = 1 at a moderate input (|u| < 2), well inside
# the bounds ±100; every static input map is monotone increasing on u >= -1.
_CUSTOM = (("plant", "custom"),)
NEW_PLANTS: dict[str, tuple[str, Settings]] = {
    "third_order_A": (
        "third-order A (roots 0.9, 0.5, -0.3), quadratic input",
        (
            *_CUSTOM,
            ("plant.A", "[1.0,-1.1,0.03,0.135]"),
            ("plant.B", "[[0.02,0.01],[0.01,0.005]]"),
        ),
    ),
    "cubic_input": (
        "cubic input nonlinearity (n = 3, monotone: b02² < 3 b01 b03)",
        (
            *_CUSTOM,
            ("plant.A", "[1.0,-1.2,0.35]"),
            ("plant.B", "[[0.05,0.02],[0.02,0.01],[0.01,0.004]]"),
        ),
    ),
    "model2_d1": (
        "model 2 with dead time d = 1 (N1 = 3, N2 = 4)",
        (("plant", "model2"), ("plant.d", 1), ("controller.N1", 3), ("controller.N2", 4)),
    ),
    "model3_d2": (
        "model 3 with dead time d = 2 (N1 = 4, N2 = 5)",
        (("plant", "model3"), ("plant.d", 2), ("controller.N1", 4), ("controller.N2", 5)),
    ),
    "high_nB": (
        "nB = 3 on both input powers",
        (
            *_CUSTOM,
            ("plant.A", "[1.0,-1.2,0.35]"),
            ("plant.B", "[[0.03,0.02,0.01,0.005],[0.01,0.005,0.003,0.002]]"),
        ),
    ),
}


def new_plant_key(case: str) -> RunKey:
    """C7 case ``case`` (of :data:`NEW_PLANTS`)."""
    return RunKey("", (*NEW_PLANTS[case][1], ("name", f"c7_{case}")), "c7")


def keys() -> list[RunKey]:
    """Every run of C7: NLGPC on each new plant."""
    return [new_plant_key(case) for case in NEW_PLANTS]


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


CLAIM = Claim(
    id="C7",
    statement="The algorithm is not restricted to a particular order of dynamics or nonlinearity",
    quote=Q_C7,
    short="any order of dynamics or nonlinearity",
    rows=ROWS,
    keys=lambda scope: keys(),
    evaluate=lambda f, j, scope: c7(f, j),
    runs=lambda k: k.group == "c7",
)
