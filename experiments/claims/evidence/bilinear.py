"""C4's evidence (model 4, bilinear): NLGPC's offset, and GPC at Table 1's and the best λ."""

from __future__ import annotations

import pandas as pd

from ..keys import RunKey
from ..plan import GPC_LAMBDAS, gpc_key
from .common import Evaluated, Frames, Judge, cols, med, offset_evidence, sign_evidence, stable
from .hammerstein import best_lambda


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
