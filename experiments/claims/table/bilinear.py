"""C4, the bilinear model 4: NLGPC gives good control; the sign of each controller's offset."""

from __future__ import annotations

from .base import OFFSET_REASON, Row, offset_row, sign_row
from .statements import Q_C4

ROWS: tuple[Row, ...] = (
    offset_row(
        "C4a",
        "C4",
        "Model 4 (bilinear): NLGPC gives good control",
        Q_C4,
        "fig7 × seeds",
        OFFSET_REASON + " GPC (no figure in the paper, model4_gpc) is unstable in "
        "{n_unstable_gpc}/{n_gpc} seeds at Table 1's λ; at the best λ = {lam_gpc:g} of its "
        "sweep {n_stable_gpc_best}/{n_gpc} are stable, median IAE_post "
        "{median_iae_post_gpc_best:.3g}.",
    ),
    sign_row("C4b", "C4", "Model 4", "fig7 × seeds"),
    sign_row("C4c", "C4", "Model 4", "model4_gpc at the best λ of its sweep × seeds", "GPC"),
)
