"""C4, the bilinear model 4: NLGPC gives good control, judged by its offset; the sign of each
controller's offset. Its rows, and their evidence: NLGPC's offset, and GPC at Table 1's and
the best λ of its sweep."""

from __future__ import annotations

import pandas as pd

from .evidence import Evaluated, Frames, Judge, cols, med, offset_evidence, sign_evidence, stable
from .gpc_fails_on_hammerstein import best_lambda
from .keys import RunKey
from .plan import GPC_LAMBDAS, gpc_key
from .spec import OFFSET_REASON, Claim, Row, Scope, offset_row, sign_row

Q_C4 = (
    "It can be observed that good control was obtained, thus showing the extended ability of "
    "the NLGPC algorithm to control bilinear systems as well."
)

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


def c4(f: Frames, j: Judge) -> Evaluated:
    nl, gp = f[RunKey("fig7")], f[gpc_key("model4_gpc", GPC_LAMBDAS[0])]
    lam = best_lambda(f, "model4_gpc")
    best = f[gpc_key("model4_gpc", lam)]
    a = offset_evidence(nl, j)
    a.facts.update(
        n_unstable_gpc=int((~stable(gp)).sum()),
        n_gpc=len(gp),
        lam_gpc=lam,
        n_stable_gpc_best=int(stable(best).sum()),
        median_iae_post_gpc_best=med(best["iae_post"]),
    )
    per_seed = pd.concat(
        [cols(nl).assign(controller="nlgpc"), cols(gp).assign(controller="gpc")],
        ignore_index=True,
    )
    ev = {
        "C4a": a,
        "C4b": sign_evidence(nl, j),
        "C4c": sign_evidence(best, j, tuning=f"lam={lam:g}"),
    }
    return ev, {"c4_model4": per_seed}


def keys(scope: Scope) -> list[RunKey]:
    """Every run of C4: NLGPC (fig 7) and GPC on model 4 over :data:`GPC_LAMBDAS`."""
    return [RunKey("fig7"), *(gpc_key("model4_gpc", lam) for lam in GPC_LAMBDAS)]


CLAIM = Claim(
    id="C4",
    statement="Model 4 (bilinear): NLGPC gives good control",
    quote=Q_C4,
    short="model 4 (bilinear): NLGPC good",
    rows=ROWS,
    keys=keys,
    evaluate=lambda f, j, scope: c4(f, j),
    runs=lambda k: k.experiment in ("fig7", "model4_gpc") and not k.group,
)
