"""C5's evidence: the mismatch cases (with the paper's noise and without), the bias of
NLGPC's weight on x, and the disturbance rows (:mod:`experiments.claims.disturbance`)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .. import disturbance
from ..analysis import level_offsets
from ..plan import MISMATCH_CASES, NLGPC_LAMBDAS, lambda_key, mismatch_key
from ..rows import Evidence
from .common import Evaluated, Frames, Judge, all_deterministic, cols, g, med, stable


def c5(f: Frames, j: Judge, disturbances: bool = True) -> Evaluated:
    ev: dict[str, Evidence] = {}
    parts, nf_parts = [], []
    for letter, (case, (text, _)) in zip("abcde", MISMATCH_CASES.items(), strict=True):
        df = f[mismatch_key(case)]
        nf = f[mismatch_key(case, noise_free=True)]
        tau = j.tau(df)
        st = stable(df)
        nf_off = float(j.offsets(nf)[0])
        offs = j.offsets(df)
        ev[f"C5{letter}"] = Evidence(
            offs,
            st,
            tau,
            tau,
            {
                "case_text": text,
                "n_unstable": int((~st).sum()),
                "n_stable": int(st.sum()),
                "n_stable_within": int(np.sum(offs[st] <= tau)),
                "premise": (
                    ": the premise of the paper's argument, a stable loop, fails in every "
                    "run, so no run reaches the steady state the claim is about"
                    if not st.any()
                    else ""
                ),
                "noise_free_offset": f"offset {g(nf_off)}" if math.isfinite(nf_off) else "unstable",
                "median_x_clips": med(df["x_clips"]),
            },
            deterministic=all_deterministic(df),
            noise=j.noise(df) if st.any() else None,  # no stable run: no offset to see
            levels=level_offsets(df, j.analysis),
        )
        parts.append(cols(df).assign(case=case))
        nf_parts.append(cols(nf).assign(case=case))

    lam_df = pd.concat(
        [f[lambda_key(lam)].assign(lam=lam) for lam in NLGPC_LAMBDAS], ignore_index=True
    )
    tau_paper = j.tau(lam_df, paper_noise=True)
    off = j.offsets(lam_df)
    pred = lam_df["lambda_bias_pred"].to_numpy()
    ev["C5λ"] = Evidence(
        off,
        ~lam_df["unstable"].astype(bool).to_numpy(),
        tau_paper,
        tau_paper,
        {
            "lambdas": list(NLGPC_LAMBDAS),
            "measured": ", ".join(g(v) for v in off),
            "predicted": ", ".join(g(v) for v in pred),
            "monotone": "growing" if bool(np.all(np.diff(off) > 0)) else "not monotone",
        },
        deterministic=all_deterministic(lam_df),
    )
    sweeps = {
        "c5_mismatch": pd.concat(parts, ignore_index=True),
        "c5_noise_free": pd.concat(nf_parts, ignore_index=True),
        "nlgpc_lambda_bias": lam_df[
            ["lam", "offset_post", "lambda_bias_pred", "max_abs_offset", "iae", "unstable"]
        ].rename(columns={"lambda_bias_pred": "predicted_bias"}),
    }
    if disturbances:
        ev.update(disturbance.disturbance_evidence(f, j.analysis, j.taus))
    return ev, sweeps
