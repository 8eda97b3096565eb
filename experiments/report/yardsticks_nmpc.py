"""The yardsticks section's lines on NMPC and the noise floor, from ``yardsticks.csv``:
the noisy runs against the minimum-variance floor, and IPOPT's record (solves, cap
stops, CPU per step, the multistart NMPC against the local one)."""

from __future__ import annotations

import pandas as pd

from ..claims.verdict import true_cells
from .format import fmt

NOISY_ROWS = ("nmpc_local", "nlgpc_fixed", "nlgpc_adaptive", "gpc_adaptive", "gpc_adaptive_lam1")
"""The noisy rows quoted against the noise floor, in this order."""


def noise_floor_lines(yard: pd.DataFrame) -> list[str]:
    """The noise floor paragraph: per model the minimum-variance floor of the noisy runs
    and each noisy controller's median ratio to it (``ratio_to_noise_floor``)."""
    if "noise_floor_post" not in yard.columns:
        return []
    noisy = yard[true_cells(yard["noise"]) & yard["noise_floor_post"].notna()]
    if noisy.empty:
        return []
    lines = [
        "With noise no controller can beat the *noise floor*, the minimum-variance bound: "
        "the expected IAE of the (d+1)-step-ahead prediction error of the plant's noise "
        "model, n σ_e √(2/π) over the window's n samples (method §10.3, "
        "`noise_floor_post`). Noisy runs are measured against it (`ratio_to_noise_floor`, "
        "median over seeds) and against noisy NMPC on the true model on the same seeds "
        "(`ratio_to_nmpc_local`), not against the noise-free limit:",
        "",
    ]
    for model in dict.fromkeys(noisy["model"]):
        m = noisy[noisy["model"] == model].set_index("controller")
        parts = [
            f"{name} {fmt(float(m.loc[name, 'ratio_to_noise_floor']))} ×"
            for name in NOISY_ROWS
            if name in m.index
        ]
        floor = float(m["noise_floor_post"].iloc[0])
        lines.append(f"- {model} with noise: floor {fmt(floor)}; {', '.join(parts)}.")
    return [*lines, ""]


def solve_lines(yard: pd.DataFrame) -> list[str]:
    """NMPC's IPOPT record over every NMPC row: solves, how many at the iteration cap,
    and the per-step CPU time (median of the rows' medians, largest step)."""
    if "solves" not in yard.columns:
        return []
    nm = yard[yard["solves"].notna()]
    if nm.empty:
        return []
    local = nm[~nm["controller"].str.startswith("nmpc_multistart")]
    multi = nm[nm["controller"].str.startswith("nmpc_multistart")]
    text = (
        f"NMPC is solved by IPOPT (CasADi, exact derivatives): {int(nm['solves'].sum())} "
        f"solves over the {len(nm)} NMPC rows, {int(nm['solves_capped'].sum())} of them "
        f"stopped at the iteration cap; per step the local NMPC took a median "
        f"{fmt(float(local['solve_ms_median'].median()))} ms of CPU"
        f" (largest {fmt(float(local['solve_ms_max'].max()))} ms)"
    )
    if not multi.empty:
        text += (
            f", the multistart one {fmt(float(multi['solve_ms_median'].median()))} ms "
            f"(largest {fmt(float(multi['solve_ms_max'].max()))} ms)"
        )
    text += " (machine-dependent; `solve_ms_*`)."
    pairs = []
    for _, r in multi.iterrows():
        twin = nm[
            (nm["model"] == r["model"])
            & (nm["noise"] == r["noise"])
            & (nm["controller"] == r["controller"].replace("multistart", "local"))
        ]
        if not twin.empty:
            a, b = float(r["median_iae_post"]), float(twin["median_iae_post"].iloc[0])
            pairs.append(a / b - 1.0)
    if pairs:
        better = [p for p in pairs if p < 0]
        text += (
            f" The best-of-starts choice per step is not the best closed loop: against the "
            f"local NMPC at the same horizons the multistart one's IAE_post is lower on "
            f"{len(better)} of {len(pairs)} rows and higher on "
            f"{sum(p > 0 for p in pairs)} (from {fmt(100 * min(pairs))} % to "
            f"{fmt(100 * max(pairs))} %)."
        )
    return [text, ""]
