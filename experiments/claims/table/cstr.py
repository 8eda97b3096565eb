"""C6, the exothermic CSTR: NLGPC controls To well with Fi within its bounds; with noise, without
the dead zone, over Ts and over the dead zone."""

from __future__ import annotations

from ..verdict import FRACTION
from .base import CLAIM, CSTR_SOURCE, SENSITIVITY, Row
from .statements import Q_C6

ROWS: tuple[Row, ...] = (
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
