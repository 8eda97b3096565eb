"""The claims table as data: every claim and sub-claim, what it needs and how it is judged.

In the spirit of the ambiguity ledger (:mod:`experiments.paper.ledger`), one entry per
row of ``results/claims.csv``: its id, the paper's statement and words, the
runs it needs, the metric, the comparison (a name in
:data:`experiments.claims.criteria.CRITERIA`), the threshold and where it comes
from, the verdict rule (:mod:`experiments.claims.verdict`), whether it counts
toward the claim's summary, and a reason template. The templates use only
fields computed from the runs (``{n_pass}``, ``{median_iae_post:.3g}`` …: the
evidence of :mod:`experiments.claims.evidence`); a test formats every template
with the evidence of a small evaluation, so a field that is not computed fails.

One module per claim family holds its rows (:mod:`.model1` C1, :mod:`.hammerstein`
C2/C3, :mod:`.model_error` C5, :mod:`.good_control` C4, C6 and C7: NLGPC controls a
plant well); :mod:`.statements` the claims and the paper's words, :mod:`.base` the
records and what the families share. The table is their rows in claim order.

Two kinds of row:

``claim``
    A statement of the paper, judged **reproduced / partly / not reproduced**.
    Rows whose statement starts with "Sensitivity:" test it under a switch of
    the ambiguity ledger; they keep that vocabulary but are not counted.
``finding``
    A property of this replication that the paper does not state (the sign of
    NLGPC's offset, the bias of its weight on x); judged in the findings'
    vocabulary (``finding: systematic`` …), never counted toward a claim.
"""

from __future__ import annotations

from . import good_control, hammerstein, model1, model_error
from .base import BEYOND, CLAIM, FINDING, SENSITIVITY, SUMMARY_KIND, Claim, Row
from .statements import CLAIM_IDS, CLAIMS_TABLE

ROWS: tuple[Row, ...] = (
    *model1.ROWS,
    *hammerstein.ROWS,
    *good_control.C4_ROWS,
    *model_error.ROWS,
    *good_control.C6_ROWS,
    *good_control.C7_ROWS,
)
ROW_IDS = tuple(r.id for r in ROWS)
# The headline comparison: GPC at the best heavy λ against NLGPC, post-start-up IAE ratio
HEADLINE = {"C2d": "model 2", "C3d": "model 3"}


def rows_of(claim: str) -> tuple[Row, ...]:
    """The rows of claim ``claim``, in table order."""
    return tuple(r for r in ROWS if r.claim == claim)


def row(rid: str) -> Row:
    """The row with id ``rid``."""
    for r in ROWS:
        if r.id == rid:
            return r
    raise KeyError(f"{rid}: not a row of the claims table")


__all__ = [
    "BEYOND",
    "CLAIM",
    "CLAIMS_TABLE",
    "CLAIM_IDS",
    "FINDING",
    "HEADLINE",
    "ROWS",
    "ROW_IDS",
    "SENSITIVITY",
    "SUMMARY_KIND",
    "Claim",
    "Row",
    "row",
    "rows_of",
]
