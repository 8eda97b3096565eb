"""C5, no steady-state error whatever the modelling error: the mismatch cases, the bias of
NLGPC's weight on x, and the disturbance rows beyond the paper (one per scenario, model
and controller, :mod:`experiments.claims.disturbance`)."""

from __future__ import annotations

from ..scenarios import SCENARIOS, gpc_label, model_label, row_id
from ..verdict import ALL_RUNS, FRACTION
from .base import BEYOND, CLAIM, FINDING, NOISE_SOURCE, Row
from .statements import Q_C5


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
