"""C4, C6 and C7, NLGPC controls a plant well: the bilinear model 4 (judged by its offset,
with the sign of each controller's offset); the exothermic CSTR (To controlled well with Fi
within its bounds; with noise, without the dead zone, over Ts and over the dead zone); the
plants that are not in the paper (not restricted to an order of dynamics or nonlinearity,
judged by NLGPC's offset)."""

from __future__ import annotations

from ..verdict import FRACTION
from .base import CLAIM, CSTR_SOURCE, OFFSET_REASON, SENSITIVITY, Row, offset_row, sign_row
from .statements import Q_C4, Q_C6, Q_C7

C4_ROWS: tuple[Row, ...] = (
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
C6_ROWS: tuple[Row, ...] = (
    *(
        Row(
            rid,
            "C6",
            CLAIM,
            statement,
            Q_C6,
            runs,
            "post-start-up max |offset|, K",
            "cstr",
            "stable, Fi in bounds, <= {threshold_value:.3g} K, settling <= {settle_max:g} samples",
            CSTR_SOURCE,
            FRACTION,
            counted,
            reason,
        )
        for rid, statement, runs, counted, reason in (
            (
                "C6a",
                "CSTR: NLGPC controls To well with Fi within its bounds (deterministic "
                "default, no noise)",
                "fig8 (noise-free: one run stands for every seed)",
                True,
                "{n_pass}/{n} runs pass (settling {median_settling:.3g} samples, IAE_post "
                "{median_iae_post:.3g} K·samples); Fi in bounds in {n_in_bounds}/{n}, on a "
                "bound {median_sat_pct:.3g} % of the samples; {median_skips:.3g} dead-zone "
                "skips ({median_skips_at_bound:.3g} with Fi on a bound), {median_x_clips:.3g} "
                "x clips.",
            ),
            (
                "C6b",
                "CSTR: as C6a with measurement noise σ = {noise_std:g} K (A18 switch)",
                "fig8 with plant.noise_std × seeds",
                True,
                "{n_pass}/{n} runs pass (median settling {median_settling:.3g} samples, "
                "IAE_post {median_iae_post:.3g} K·samples); Fi in bounds in {n_in_bounds}/{n}, "
                "on a bound {median_sat_pct:.3g} % of the samples (median); "
                "{median_skips:.3g} dead-zone skips ({median_skips_at_bound:.3g} with Fi on "
                "a bound).",
            ),
            (
                "C6c",
                f"{SENSITIVITY} C6b with the dead zone off (A8, δ = 0)",
                "fig8 with plant.noise_std and estimator.dead_zone=0 × seeds",
                False,
                "{n_pass}/{n} runs pass (median settling {median_settling:.3g} samples, "
                "IAE_post {median_iae_post:.3g} K·samples).",
            ),
            (
                "C6d",
                f"{SENSITIVITY} C6a over the sampling interval Ts ∈ {{ts_grid}} min (A11)",
                "fig8 over plant.Ts_min (RK4 sub-step kept), first seed",
                False,
                "{n_pass}/{n} intervals pass (failing: {failures}).",
            ),
            (
                "C6e",
                f"{SENSITIVITY} C6a over the dead zone δ ∈ {{dz_grid}} (A8)",
                "fig8 over estimator.dead_zone, first seed",
                False,
                "{n_pass}/{n} pass (failing: {failures}); skipped updates with Fi on a bound: "
                "{skips_by_dead_zone}.",
            ),
        )
    ),
)
C7_ROWS: tuple[Row, ...] = (
    *(
        offset_row(
            f"C7{letter}",
            "C7",
            "Not restricted to an order or nonlinearity: {case_text}",
            Q_C7,
            "the new plant × seeds (controller structure = the plant's)",
            OFFSET_REASON[:-2] + ", max |u| {median_max_abs_u:.3g}).",
        )
        for letter in "abcde"
    ),
)
