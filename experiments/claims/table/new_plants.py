"""C7, plants that are not in the paper: not restricted to an order of dynamics or nonlinearity."""

from __future__ import annotations

from .base import OFFSET_REASON, Row, offset_row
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
