"""C1, model 1 (linear): NLGPC and GPC similar, NLGPC more active at the setpoint changes."""

from __future__ import annotations

from ..verdict import FRACTION
from .base import (
    ACTIVE_SOURCE,
    CLAIM,
    CONCENTRATION_SOURCE,
    SENSITIVITY,
    SIMILAR_SOURCE,
    Row,
)
from .statements import Q_C1

ROWS: tuple[Row, ...] = (
    Row(
        "C1a",
        "C1",
        CLAIM,
        "Model 1: NLGPC (fig 1) and GPC (fig 2) give similar responses",
        Q_C1,
        "fig1, fig2 × seeds, paired by seed",
        "post-start-up IAE ratio NLGPC/GPC (paired by seed)",
        "within a factor",
        "in [{band_lo:.2f}, {band_hi:.2f}]",
        SIMILAR_SOURCE,
        FRACTION,
        True,
        "{n_pass}/{n} seeds within the band (median IAE_post NLGPC {median_iae_post:.3g}, "
        "GPC {median_iae_post_gpc:.3g}; whole-run IAE ratio {median_iae_ratio:.3g}"
        "{saturated_note}).",
    ),
    Row(
        "C1b",
        "C1",
        CLAIM,
        "Model 1: NLGPC is more active at setpoint changes",
        Q_C1,
        "fig1, fig2 × seeds, paired by seed",
        "mean |Δu| per sample in [c−N2, c+N2) around changes, ratio NLGPC/GPC",
        ">",
        "> {threshold_value:g}",
        ACTIVE_SOURCE,
        FRACTION,
        True,
        "{n_pass}/{n} seeds. Away from the changes the ratio is {median_act_between:.3g} "
        "(whole-run Σ|Δu| ratio {median_tv_ratio:.3g}); B1's zero at {b1_zero:.3g}.",
    ),
    Row(
        "C1c",
        "C1",
        CLAIM,
        f"{SENSITIVITY} C1a without noise (plant.noise_var=0)",
        Q_C1,
        "fig1, fig2 noise-free, first seed",
        "post-start-up IAE ratio NLGPC/GPC, noise-free",
        "within a factor",
        "in [{band_lo:.2f}, {band_hi:.2f}]",
        SIMILAR_SOURCE,
        FRACTION,
        False,
        "Noise-free ratio {median:.3g} ({n_pass}/{n} within the band), against C1a's median "
        "{median_ratio_noisy:.3g} with the paper's noise.",
    ),
    Row(
        "C1d",
        "C1",
        CLAIM,
        "Model 1: NLGPC's extra activity is concentrated at the setpoint changes",
        Q_C1,
        "fig1, fig2 × seeds, paired by seed",
        "(NLGPC/GPC activity ratio near changes) / (the same ratio between changes)",
        ">",
        "> {threshold_value:g}",
        CONCENTRATION_SOURCE,
        FRACTION,
        True,
        "{n_pass}/{n} seeds (median ratio near changes {median_act_change:.3g}, between "
        "{median_act_between:.3g}).",
    ),
)
