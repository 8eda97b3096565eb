"""The claims table as data: every claim and sub-claim, what it needs and how it is judged.

In the spirit of the ambiguity ledger (:mod:`experiments.paper.ledger`), one entry per
row of ``results/claims.csv``: its id, the paper's statement and words, the
runs it needs, the metric, the comparison (a name in
:data:`experiments.claims.criteria.CRITERIA`), the threshold and where it comes
from, the verdict rule (:mod:`experiments.claims.verdict`), whether it counts
toward the claim's summary, and a reason template. The templates use only
fields computed from the runs (``{n_pass}``, ``{median_iae_post:.3g}`` …: the
evidence of each claim's module); a test formats every template
with the evidence of a small evaluation, so a field that is not computed fails.

One module per claim, named after what it claims, holds its rows and its evidence
(:mod:`.similar_on_linear` C1, :mod:`.gpc_fails_on_hammerstein` C2 and C3 ("as C2"),
:mod:`.good_on_bilinear` C4, :mod:`.no_steady_state_error` C5 with the disturbance rows
of :mod:`.disturbance`, :mod:`.good_on_cstr` C6, :mod:`.not_restricted` C7);
each exports its :class:`~experiments.claims.spec.Claim` (statement, the paper's words,
rows, runs and evidence), which :data:`CLAIMS_TABLE` lists in claim order; :mod:`.spec`
holds the records and what the claims share, and :mod:`.evidence` what their evidence
shares. The table is their rows in claim order.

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

from . import (
    good_on_bilinear,
    good_on_cstr,
    gpc_fails_on_hammerstein,
    no_steady_state_error,
    not_restricted,
    similar_on_linear,
)
from .spec import BEYOND, CLAIM, FINDING, SENSITIVITY, SUMMARY_KIND, Claim, Row  # noqa: F401

# The claims C1–C7 in the table's order: each claim's module exports its claim.
CLAIMS_TABLE: tuple[Claim, ...] = (
    similar_on_linear.CLAIM,
    gpc_fails_on_hammerstein.C2,
    gpc_fails_on_hammerstein.C3,
    good_on_bilinear.CLAIM,
    no_steady_state_error.CLAIM,
    good_on_cstr.CLAIM,
    not_restricted.CLAIM,
)
CLAIM_IDS = tuple(c.id for c in CLAIMS_TABLE)
ROWS: tuple[Row, ...] = tuple(r for c in CLAIMS_TABLE for r in c.rows)
ROW_IDS = tuple(r.id for r in ROWS)
# The headline comparison: GPC at the best heavy λ against NLGPC, post-start-up IAE ratio
HEADLINE = {"C2d": "model 2", "C3d": "model 3"}


def rows_of(claim: str) -> tuple[Row, ...]:
    """The rows of claim ``claim``, in table order."""
    return tuple(r for r in ROWS if r.claim == claim)


def claim_of(claim: str) -> Claim:
    """The claim with id ``claim`` (``C4``)."""
    for c in CLAIMS_TABLE:
        if c.id == claim:
            return c
    raise KeyError(f"{claim}: not a claim of the claims table, choose from {list(CLAIM_IDS)}")


def row(rid: str) -> Row:
    """The row with id ``rid``."""
    for r in ROWS:
        if r.id == rid:
            return r
    raise KeyError(f"{rid}: not a row of the claims table")
