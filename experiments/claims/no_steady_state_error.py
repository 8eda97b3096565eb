"""C5, no steady-state error whatever the modelling error: the mismatch cases (with the paper's
noise and without), the bias of NLGPC's weight on x, and the disturbance rows beyond the paper
(one per scenario, model and controller, :mod:`experiments.claims.disturbance`). Their rows and
their evidence."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from . import disturbance
from .analysis import level_offsets
from .evidence import Evaluated, Frames, Judge, all_deterministic, cols, g, med, stable
from .plan import MISMATCH_CASES, NLGPC_LAMBDAS, lambda_key, mismatch_key
from .rows import Evidence
from .scenarios import SCENARIOS, gpc_label, model_label, row_id
from .spec import BEYOND, CLAIM, FINDING, NOISE_SOURCE, Row
from .statements import Q_C5
from .verdict import ALL_RUNS, FRACTION


def disturbance_rows() -> tuple[Row, ...]:
    """C5 beyond model error: per disturbance scenario and model, NLGPC's row and GPC's
    (the same test for both controllers; neither counted). See
    :mod:`experiments.claims.disturbance`."""
    out = []
    for sc in SCENARIOS:
        what = sc.claim.split(":", 1)[1].strip().removeprefix("NLGPC ").removesuffix(" (CSTR)")
        for model in sc.models:
            for ctl in ("nlgpc", "gpc"):
                who = "NLGPC" if ctl == "nlgpc" else f"GPC ({gpc_label(model)})"
                out.append(
                    Row(
                        row_id(sc, model, ctl),
                        "C5",
                        CLAIM,
                        f"{BEYOND} {model_label(model)}: {who} {what}",
                        Q_C5,
                        f"{' '.join(sc.overrides)} and without it, {sc.samples} samples × seeds",
                        "max over the segments from sample {after:g} of |offset|{beyond_floor} "
                        f"({' '.join(sc.overrides)}; inf if unstable)",
                        "stable and <=",
                        "stable and <= {threshold_value:.3g}",
                        NOISE_SOURCE + "; the floor: the plant's steady-state map after the "
                        "disturbance over the inputs in bounds (X4, method §11.1)",
                        FRACTION,
                        False,
                        "{n_pass}/{n} runs stable and within {threshold_value:.3g}{floor_note} "
                        "after the disturbance ({n_left_out} seed(s) unstable without it left "
                        "out; median |offset| {median_raw:.3g}); {other} median "
                        "{median_other:.3g}.",
                        "Not testable: every seed is unstable without the disturbance, so none "
                        "says anything about it.",
                    )
                )
    return tuple(out)


ROWS: tuple[Row, ...] = (
    *(
        Row(
            f"C5{letter}",
            "C5",
            CLAIM,
            "No steady-state error whatever the modelling error: {case_text}",
            Q_C5,
            "the mismatch case × seeds; noise-free, first seed",
            "post-start-up max |offset| (inf if unstable)",
            "stable and <=",
            "stable and <= {threshold_value:.3g}",
            NOISE_SOURCE + "; n counts every run: an unstable run has no steady state, so it "
            "fails the claim of no steady-state error (the reason gives the stable runs)",
            FRACTION,
            True,
            "{n_pass}/{n} seeds stable and within it ({n_unstable} of {n} unstable{premise}; "
            "{n_stable_within} of the {n_stable} stable seeds within it). Noise-free the same "
            "mismatch: {noise_free_offset} (median {median_x_clips:.3g} x clips).",
        )
        for letter in "abcde"
    ),
    Row(
        "C5λ",
        "C5",
        FINDING,
        "With a perfect model, NLGPC's steady-state error from its weight on x stays below "
        "the paper's noise for every λ swept (model 1, true parameters, noise-free)",
        "",
        "fig1, fixed estimator, noise-free, λ ∈ NLGPC_LAMBDAS, first seed",
        "post-start-up max |offset| over λ ∈ {lambdas}",
        "<=",
        "<= {threshold_value:.3g} (model 1's noise threshold at the paper's noise)",
        NOISE_SOURCE + " at the paper's noise variance",
        ALL_RUNS,
        False,
        "Measured {measured} vs predicted w·κ/(1+κ), κ = λA(1)/Σ_i s_i: {predicted} "
        "({monotone} with λ); {n_pass}/{n} λ values below {threshold_value:.3g}.",
    ),
    *disturbance_rows(),
)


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
