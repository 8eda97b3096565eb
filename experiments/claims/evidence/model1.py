"""C1's evidence: NLGPC against GPC on model 1, paired by seed (and noise-free)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..keys import RunKey
from ..plan import NOISE_FREE
from ..rows import Evidence
from ..thresholds import MORE_ACTIVE_RATIO, SIMILAR_FACTOR
from .common import (
    Evaluated,
    Frames,
    Judge,
    all_deterministic,
    level_ratios,
    med,
    ratio_noise,
    saturated_note,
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
