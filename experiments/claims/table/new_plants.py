"""C7, plants that are not in the paper: not restricted to an order of dynamics or nonlinearity."""

from __future__ import annotations

from ..verdict import FRACTION
from .base import CLAIM, NOISE_SOURCE, OFFSET_REASON, Row
from .statements import Q_C7

ROWS: tuple[Row, ...] = (
    *(
        Row(
            f"C7{letter}",
            "C7",
            CLAIM,
            "Not restricted to an order or nonlinearity: {case_text}",
            Q_C7,
            "the new plant × seeds (controller structure = the plant's)",
            "post-start-up max |offset| (inf if unstable)",
            "stable and <=",
            "stable and <= {threshold_value:.3g}",
            NOISE_SOURCE,
            FRACTION,
            True,
            OFFSET_REASON[:-2] + ", max |u| {median_max_abs_u:.3g}).",
        )
        for letter in "abcde"
    ),
)
