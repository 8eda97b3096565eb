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
from .keys import NOISE_FREE, RunKey
from .rows import Evidence
from .scenarios import SCENARIOS, gpc_label, model_label, row_id
from .spec import BEYOND, FINDING, NOISE_SOURCE, Claim, Row
from .verdict import ALL_RUNS

Q_C5 = (
    "hence confirming that the NLGPC has no steady-state errors irrespective of any presence "
    "of modeling errors."
)

# --- The runs ----------------------------------------------------------------------------------
NLGPC_LAMBDAS = (1e-4, 1e-3, 1e-2, 0.1, 1.0)  # C5λ, NLGPC's weight on x itself (eq. 33)
# C5: NLGPC with deliberately wrong model structures (adaptive, the paper's noise).
MISMATCH_CASES: dict[str, tuple[str, RunKey]] = {
    "model3_with_model2_structure": (
        "model 3 plant, nB = [1, 1] (model 2's structure: B_j one degree short)",
        RunKey("fig5", (("controller.model.nB", "[1,1]"),), "c5"),
    ),
    "model2_linear_controller": (
        "model 2 plant, linear controller nB = [1] (no u² term)",
        RunKey("fig3", (("controller.model.nB", "[1]"),), "c5"),
    ),
    "model4_no_bilinear": (
        "model 4 plant, controller without the bilinear term",
        RunKey("fig7", (("controller.model.bilinear", False),), "c5"),
    ),
    "model2_first_order_A": (
        "model 2 plant, nA = 1 (A one order short)",
        RunKey("fig3", (("controller.model.nA", 1),), "c5"),
    ),
    "model4_linear_controller": (
        "model 4 plant, linear controller nB = [1], no bilinear term",
        RunKey(
            "fig7", (("controller.model.nB", "[1]"), ("controller.model.bilinear", False)), "c5"
        ),
    ),
}


def mismatch_key(case: str, noise_free: bool = False) -> RunKey:
    """C5 case ``case`` (of :data:`MISMATCH_CASES`), with the paper's noise or without."""
    key = MISMATCH_CASES[case][1]
    return (
        RunKey(key.experiment, (*key.settings, NOISE_FREE), "c5_noise_free") if noise_free else key
    )


def lambda_key(lam: float) -> RunKey:
    """C5λ: NLGPC with the true model (fixed estimator), noise-free, model 1, weight ``lam``."""
    return RunKey(
        "fig1",
        (("estimator", "fixed"), NOISE_FREE, ("controller.lam", float(lam))),
        "c5_lambda",
    )


def keys(disturbances: bool = True) -> list[RunKey]:
    """Every run of C5: each mismatch case with the paper's noise and without, the λ sweep
    and (``disturbances``) the disturbance rows' runs."""
    cases = [mismatch_key(c, noise_free) for c in MISMATCH_CASES for noise_free in (False, True)]
    lams = [lambda_key(lam) for lam in NLGPC_LAMBDAS]
    return [*cases, *lams, *(disturbance.disturbance_keys() if disturbances else ())]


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
                        f"{BEYOND} {model_label(model)}: {who} {what}",
                        Q_C5,
                        f"{' '.join(sc.overrides)} and without it, {sc.samples} samples × seeds",
                        "max over the segments from sample {after:g} of |offset|{beyond_floor} "
                        f"({' '.join(sc.overrides)}; inf if unstable)",
                        "stable and <=",
                        "stable and <= {threshold_value:.3g}",
                        NOISE_SOURCE + "; the floor: the plant's steady-state map after the "
                        "disturbance over the inputs in bounds (X4, method §11.1)",
                        "{n_pass}/{n} runs stable and within {threshold_value:.3g}{floor_note} "
                        "after the disturbance ({n_left_out} seed(s) unstable without it left "
                        "out; median |offset| {median_raw:.3g}); {other} median "
                        "{median_other:.3g}.",
                        counted=False,
                        untestable="Not testable: every seed is unstable without the "
                        "disturbance, so none says anything about it.",
                    )
                )
    return tuple(out)


ROWS: tuple[Row, ...] = (
    *(
        Row(
            f"C5{letter}",
            "C5",
            "No steady-state error whatever the modelling error: {case_text}",
            Q_C5,
            "the mismatch case × seeds; noise-free, first seed",
            "post-start-up max |offset| (inf if unstable)",
            "stable and <=",
            "stable and <= {threshold_value:.3g}",
            NOISE_SOURCE + "; n counts every run: an unstable run has no steady state, so it "
            "fails the claim of no steady-state error (the reason gives the stable runs)",
            "{n_pass}/{n} seeds stable and within it ({n_unstable} of {n} unstable{premise}; "
            "{n_stable_within} of the {n_stable} stable seeds within it). Noise-free the same "
            "mismatch: {noise_free_offset} (median {median_x_clips:.3g} x clips).",
        )
        for letter in "abcde"
    ),
    Row(
        "C5λ",
        "C5",
        "With a perfect model, NLGPC's steady-state error from its weight on x stays below "
        "the paper's noise for every λ swept (model 1, true parameters, noise-free)",
        "",
        "fig1, fixed estimator, noise-free, λ ∈ NLGPC_LAMBDAS, first seed",
        "post-start-up max |offset| over λ ∈ {lambdas}",
        "<=",
        "<= {threshold_value:.3g} (model 1's noise threshold at the paper's noise)",
        NOISE_SOURCE + " at the paper's noise variance",
        "Measured {measured} vs predicted w·κ/(1+κ), κ = λA(1)/Σ_i s_i: {predicted} "
        "({monotone} with λ); {n_pass}/{n} λ values below {threshold_value:.3g}.",
        counted=False,
        kind=FINDING,
        rule=ALL_RUNS,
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


CLAIM = Claim(
    id="C5",
    statement="NLGPC has no steady-state error whatever the modelling error (§3.1.2)",
    quote=Q_C5,
    short="no steady-state error whatever the model error",
    rows=ROWS,
    keys=lambda scope: keys(scope.disturbances),
    evaluate=lambda f, j, scope: c5(f, j, scope.disturbances),
    runs=lambda k: k.group.startswith("c5"),
    row_runs=lambda rid: (
        (lambda k: k.group == disturbance.DISTURBANCE_GROUP) if rid.startswith("C5-") else None
    ),
)
