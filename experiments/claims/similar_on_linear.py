"""C1, model 1 (linear): NLGPC and GPC give similar responses, NLGPC more active at the setpoint
changes. Its rows, and their evidence: NLGPC against GPC on model 1, paired by seed (and
noise-free)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .evidence import (
    Evaluated,
    Frames,
    Judge,
    all_deterministic,
    level_ratios,
    med,
    ratio_noise,
    saturated_note,
)
from .keys import NOISE_FREE, RunKey
from .rows import Evidence
from .spec import (
    ACTIVE_SOURCE,
    CONCENTRATION_SOURCE,
    SENSITIVITY,
    SIMILAR_SOURCE,
    Claim,
    Row,
    Scope,
)
from .thresholds import MORE_ACTIVE_RATIO, SIMILAR_FACTOR

Q_C1 = (
    "for a linear process model, the general form of NLGPC produces a response similar to "
    "that of the GPC. However, the NLGPC seems to be more active at the instant of setpoint "
    "change."
)

ROWS: tuple[Row, ...] = (
    Row(
        "C1a",
        "C1",
        "Model 1: NLGPC (fig 1) and GPC (fig 2) give similar responses",
        Q_C1,
        "fig1, fig2 × seeds, paired by seed",
        "post-start-up IAE ratio NLGPC/GPC (paired by seed)",
        "within a factor",
        "in [{band_lo:.2f}, {band_hi:.2f}]",
        SIMILAR_SOURCE,
        "{n_pass}/{n} seeds within the band (median IAE_post NLGPC {median_iae_post:.3g}, "
        "GPC {median_iae_post_gpc:.3g}; whole-run IAE ratio {median_iae_ratio:.3g}"
        "{saturated_note}).",
    ),
    Row(
        "C1b",
        "C1",
        "Model 1: NLGPC is more active at setpoint changes",
        Q_C1,
        "fig1, fig2 × seeds, paired by seed",
        "mean |Δu| per sample in [c−N2, c+N2) around changes, ratio NLGPC/GPC",
        ">",
        "> {threshold_value:g}",
        ACTIVE_SOURCE,
        "{n_pass}/{n} seeds. Away from the changes the ratio is {median_act_between:.3g} "
        "(whole-run Σ|Δu| ratio {median_tv_ratio:.3g}); B1's zero at {b1_zero:.3g}.",
    ),
    Row(
        "C1c",
        "C1",
        f"{SENSITIVITY} C1a without noise (plant.noise_var=0)",
        Q_C1,
        "fig1, fig2 noise-free, first seed",
        "post-start-up IAE ratio NLGPC/GPC, noise-free",
        "within a factor",
        "in [{band_lo:.2f}, {band_hi:.2f}]",
        SIMILAR_SOURCE,
        "Noise-free ratio {median:.3g} ({n_pass}/{n} within the band), against C1a's median "
        "{median_ratio_noisy:.3g} with the paper's noise.",
        counted=False,
    ),
    Row(
        "C1d",
        "C1",
        "Model 1: NLGPC's extra activity is concentrated at the setpoint changes",
        Q_C1,
        "fig1, fig2 × seeds, paired by seed",
        "(NLGPC/GPC activity ratio near changes) / (the same ratio between changes)",
        ">",
        "> {threshold_value:g}",
        CONCENTRATION_SOURCE,
        "{n_pass}/{n} seeds (median ratio near changes {median_act_change:.3g}, between "
        "{median_act_between:.3g}).",
    ),
)


def c1(f: Frames, j: Judge) -> Evaluated:
    nl, gp = f[RunKey("fig1")], f[RunKey("fig2")]
    if not (nl["seed"].to_numpy() == gp["seed"].to_numpy()).all():
        raise RuntimeError("C1: NLGPC and GPC runs are not paired by seed")
    # Same seed → same noise sequence ξ: the comparison is paired seed by seed.
    ratio = nl["iae_post"].to_numpy() / gp["iae_post"].to_numpy()
    act = nl["act_change"].to_numpy() / gp["act_change"].to_numpy()
    act_far = nl["act_between"].to_numpy() / gp["act_between"].to_numpy()
    tv = nl["tv_u"].to_numpy() / gp["tv_u"].to_numpy()
    nf_ratio = (
        f[RunKey("fig1", (NOISE_FREE,))]["iae_post"].to_numpy()
        / f[RunKey("fig2", (NOISE_FREE,))]["iae_post"].to_numpy()
    )
    with np.errstate(invalid="ignore"):
        concentration = act / act_far
    det, det_nf = (
        all_deterministic(nl, gp),
        all_deterministic(f[RunKey("fig1", (NOISE_FREE,))], f[RunKey("fig2", (NOISE_FREE,))]),
    )
    band = {"band_lo": 1.0 / SIMILAR_FACTOR, "band_hi": SIMILAR_FACTOR}
    all_stable = np.full(ratio.size, True)
    ev = {
        "C1a": Evidence(
            ratio,
            all_stable,
            SIMILAR_FACTOR,
            SIMILAR_FACTOR,
            {
                **band,
                "median_iae_post": med(nl["iae_post"]),
                "median_iae_post_gpc": med(gp["iae_post"]),
                "median_iae_ratio": med(nl["iae"] / gp["iae"]),
                "saturated_note": saturated_note(nl).removeprefix("; ").join(("; NLGPC: ", ""))
                if saturated_note(nl)
                else "",
            },
            deterministic=det,
            noise=ratio_noise(ratio, det, within=True),
            levels=level_ratios(nl, gp),
        ),
        "C1b": Evidence(
            act,
            all_stable,
            MORE_ACTIVE_RATIO,
            MORE_ACTIVE_RATIO,
            {
                "median_act_between": med(act_far),
                "median_tv_ratio": med(tv),
                "b1_zero": med(nl["b1_zero"]),
            },
            deterministic=det,
            noise=ratio_noise(act, det),
        ),
        "C1c": Evidence(
            nf_ratio,
            np.full(nf_ratio.size, True),
            SIMILAR_FACTOR,
            SIMILAR_FACTOR,
            {**band, "median_ratio_noisy": med(ratio)},
            deterministic=det_nf,
            noise=ratio_noise(nf_ratio, det_nf, within=True),
            levels=level_ratios(f[RunKey("fig1", (NOISE_FREE,))], f[RunKey("fig2", (NOISE_FREE,))]),
        ),
        "C1d": Evidence(
            concentration,
            all_stable,
            1.0,
            1.0,
            {"median_act_change": med(act), "median_act_between": med(act_far)},
            deterministic=det,
            noise=ratio_noise(concentration, det),
        ),
    }
    sweep = pd.DataFrame(
        {
            "seed": nl["seed"],
            "iae_post_nlgpc": nl["iae_post"],
            "iae_post_gpc": gp["iae_post"],
            "iae_post_ratio": ratio,
            "iae_nlgpc": nl["iae"],
            "iae_gpc": gp["iae"],
            "act_change_nlgpc": nl["act_change"],
            "act_change_gpc": gp["act_change"],
            "act_change_ratio": act,
            "act_between_ratio": act_far,
            "tv_u_ratio": tv,
            "offset_post_nlgpc": nl["offset_post"],
            "offset_post_gpc": gp["offset_post"],
            "status_nlgpc": nl["status"],
            "status_gpc": gp["status"],
        }
    )
    return ev, {"c1_model1": sweep}


def keys(scope: Scope) -> list[RunKey]:
    """Every run of C1: NLGPC (fig 1) and GPC (fig 2) on model 1, with noise and without."""
    return [
        RunKey("fig1"),
        RunKey("fig2"),
        RunKey("fig1", (NOISE_FREE,)),
        RunKey("fig2", (NOISE_FREE,)),
    ]


CLAIM = Claim(
    id="C1",
    statement="Model 1 (linear): NLGPC and GPC give similar responses; NLGPC more active at "
    "setpoint changes",
    quote=Q_C1,
    short="NLGPC ≈ GPC on a linear plant; NLGPC more active at changes",
    rows=ROWS,
    keys=keys,
    evaluate=lambda f, j, scope: c1(f, j),
    runs=lambda k: k.experiment in ("fig1", "fig2") and not k.group,
)
