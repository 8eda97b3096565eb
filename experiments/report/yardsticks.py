"""Section "Yardsticks": the floors and the limit, from ``yardsticks.csv`` and
``yardsticks_limit.csv`` (``templates/yardsticks.md.j2``)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..claims.verdict import true_cells
from .format import figure_lines, fmt, markdown_table, render, span
from .inputs import read_input

YARDSTICKS_CAPTION = (
    "Rows = floor, columns = model: the median paired ratio per adaptive controller, with "
    "noise (filled, whiskers 10–90 % of the seeds) and without (open); a triangle at the "
    "top marks an unstable entry."
)


LIMIT_CAPTION = (
    "Top, per model: the noise-free post-start-up IAE of NMPC against its horizon N2 "
    "(N1 = 1, Nu = N2), the limit (black, dotted: +10 %), the whole-run limit's "
    "post-start-up IAE (grey dash-dot) and the other controllers as lines (right axis: the "
    "ratio to the limit; open squares: the multistart NMPC); the CSTR by segment. Bottom: "
    "with noise, each controller's post-start-up IAE over the noise floor (the "
    "minimum-variance bound, the line at 1), median and 10–90 % of the seeds, noisy NMPC "
    "on the true model beside NLGPC and GPC."
)


YARDSTICK_FLOORS = {
    "nmpc_local": "NMPC on the true model",
    "nlgpc_fixed": "NLGPC with the true θ",
}


YARDSTICK_ADAPTIVE = {
    "nlgpc_adaptive": "adaptive NLGPC",
    "gpc_adaptive": "adaptive GPC at Table 1's λ = 1e-4",
    "gpc_adaptive_lam1": "adaptive GPC at λ = 1",
}


def _ratio_cell(r: pd.Series, floor: str, prefix: str = "ratio_to_") -> str:
    """``median (q10–q90)`` of a yardstick ratio (the median alone for one seed)."""
    med = fmt(r[f"{prefix}{floor}"])
    q10, q90 = r.get(f"{prefix}{floor}_q10"), r.get(f"{prefix}{floor}_q90")
    if q10 is None or q90 is None or int(r["seeds"]) < 2:
        return med
    return f"{med} ({fmt(q10)}–{fmt(q90)})"


def yardstick_findings(yard: pd.DataFrame) -> list[str]:
    """One line per noise setting and adaptive controller: its ratios over the models
    (the spread of the per-model medians) and the models where it is unstable. Models
    without the floors (the CSTR) are left out."""
    lines = []
    yard = yard[yard["ratio_to_nmpc_local"].notna()]
    noise = true_cells(yard["noise"])
    for noisy in (True, False):
        sub = yard[noise == noisy]
        if sub.empty:
            continue
        if noisy:
            where = (
                f"With noise (σ² = {sub['noise_var'].iloc[0]:g}, {int(sub['seeds'].max())} seeds)"
            )
        else:
            where = "Without noise (one run)"
        for ctl, name in YARDSTICK_ADAPTIVE.items():
            s = sub[sub["controller"] == ctl]
            if s.empty:
                continue
            inf = s.loc[np.isinf(s["ratio_to_nmpc_local"].astype(float)), "model"].tolist()
            fin = s[~s["model"].isin(inf)]
            text = f"- {where}, {name}: "
            if not fin.empty:
                text += (
                    f"{span(fin['ratio_to_nmpc_local'])} × the IAE of NMPC on the true model and "
                    f"{span(fin['ratio_to_nlgpc_fixed'])} × that of NLGPC with the true "
                    f"parameters ({', '.join(fin['model'])})"
                )
            if inf:
                text += "; " if not fin.empty else ""
                who = "more than half the seeds unstable" if noisy else "unstable"
                text += f"{who} on {', '.join(inf)} (ratio inf)"
            lines.append(text + ".")
    return lines


LIMIT_NAMES = {"optimal": "the limit", "optimal_whole": "the whole-run limit"}
WHOLE_HEAD = "IAE whole / whole-run limit (10–90 %)"  # the headline ratio: like for like
POST_HEAD = "IAE post / limit (10–90 %)"  # the post-start-up IAE over the limit


LIMIT_MEASURE = {"optimal": "median_iae_post", "optimal_whole": "median_iae_whole"}  # what each
# limit minimises: the post-start-up IAE, the whole run's from the first output an input moves


LIMIT_ZERO = 1e-6  # experiments.studies.yardsticks.ZERO_IAE: a limit below it is zero (deadbeat)


def _ratio(v: float, lim: float) -> float:
    """``v / lim`` with a limit below :data:`LIMIT_ZERO` read as zero (1 for 0/0)."""
    if not (math.isfinite(lim) and math.isfinite(v)):
        return math.inf if math.isinf(v) else math.nan
    if lim < LIMIT_ZERO:
        return 1.0 if v < LIMIT_ZERO else math.inf
    return v / lim


def _solver_line(sol: pd.DataFrame, model: str, name: str) -> str:
    """How the solver fared on one limit: its best start, the spread of the starts and
    the stages' exit statuses (``results/yardsticks_limit.csv``)."""
    s = sol[(sol["model"] == model) & (sol["controller"] == name)]
    stages = s[s["stage"] > 0]
    final = s[s["stage"] == s.groupby("start")["stage"].transform("max")]
    best = s.loc[s["best"].astype(bool), "start"].iloc[0]
    vals = final.groupby("start")["iae"].min()
    lo, hi = float(vals.min()), float(vals.max())
    gap = 0.0 if hi == lo else ((hi - lo) / lo if lo > 0 else math.inf)
    codes = stages["status"].astype(int).value_counts()
    words = {0: "converged", 1: "at the iteration limit", 2: "stopped in the line search"}
    parts = [f"{int(n)} {words.get(int(c), f'status {int(c)}')}" for c, n in codes.items()]
    spread = (
        f"all below {fmt(LIMIT_ZERO)} (zero)"
        if hi < LIMIT_ZERO
        else f"within {fmt(gap)} of each other (relative; {fmt(lo)}–{fmt(hi)})"
    )
    return (
        f"best start `{best}`, the {len(vals)} starts' final IAEs {spread}; of the "
        f"{len(stages)} stages {', '.join(parts)}"
    )


def limit_lines(yard: pd.DataFrame, sol: pd.DataFrame | None) -> list[str]:
    """The limit paragraph: per model its value, how far the whole-run limit is, the
    solver's outcome and at which NMPC horizon the sweep comes within 10 %."""
    free = yard[~true_cells(yard["noise"])]
    lines = []
    for model in dict.fromkeys(free["model"]):
        m = free[free["model"] == model].set_index("controller")
        if "optimal" not in m.index:
            continue
        lim = float(m.loc["optimal", "median_iae_post"])
        text = f"- {model}: the limit's post-start-up IAE is {fmt(lim)}"
        if lim < LIMIT_ZERO:
            text += " (zero to the solver's precision: deadbeat; every ratio to it is inf)"
        if "optimal_whole" in m.index:
            whole = float(m.loc["optimal_whole", "median_iae_post"])
            text += f"; the whole-run limit's is {fmt(whole)} ({fmt(_ratio(whole, lim))} ×)"
            if "median_iae_whole" in m.columns:
                text += (
                    f", its whole-run IAE {fmt(float(m.loc['optimal_whole', 'median_iae_whole']))}"
                    f" (the limit's {fmt(float(m.loc['optimal', 'median_iae_whole']))})"
                )
        nl = float(m.loc["nlgpc_adaptive", "median_iae_post"])
        if "optimal_whole" in m.index and "median_iae_whole" in m.columns:  # like for like
            nw = float(m.loc["nlgpc_adaptive", "median_iae_whole"])
            lw = float(m.loc["optimal_whole", "median_iae_whole"])
            text += (
                f"; noise-free adaptive NLGPC's whole-run IAE {fmt(nw)} "
                f"({fmt(_ratio(nw, lw))} × the whole-run limit's), post-start-up {fmt(nl)} "
                f"({fmt(_ratio(nl, lim))} × the limit's)"
            )
        else:
            text += f"; noise-free adaptive NLGPC {fmt(nl)} ({fmt(_ratio(nl, lim))} ×)"
        sweep = m[m.index.str.startswith("nmpc_local_N")].sort_values("N2")
        if not sweep.empty:
            for name, col in LIMIT_MEASURE.items():
                if name not in m.index or col not in m.columns:
                    continue
                ref = float(m.loc[name, col])
                r = [_ratio(float(v), ref) for v in sweep[col]]
                ok = [int(n) for n, x in zip(sweep["N2"], r, strict=True) if x <= 1.1]
                text += (
                    f"; NMPC within 10 % of {LIMIT_NAMES[name]} from N2 = {ok[0]}"
                    if ok
                    else f"; NMPC within 10 % of {LIMIT_NAMES[name]} at no horizon up to "
                    f"N2 = {int(sweep['N2'].max())} (best {fmt(min(r))} ×)"
                )
        if sol is not None:
            text += f". Solver: {_solver_line(sol, model, 'optimal')}"
        lines.append(text + ".")
    return lines


def horizon_table(yard: pd.DataFrame) -> pd.DataFrame:
    """Per model, NMPC's noise-free post-start-up IAE at each horizon of the sweep over
    the limit's, and its whole-run IAE over the whole-run limit's."""
    free = yard[~true_cells(yard["noise"])]
    rows = []
    for model in dict.fromkeys(free["model"]):
        m = free[free["model"] == model].set_index("controller")
        sweep = m[m.index.str.startswith("nmpc_local_N")].sort_values("N2")
        if sweep.empty or "optimal" not in m.index:
            continue
        lim = float(m.loc["optimal", "median_iae_post"])
        has_whole = "optimal_whole" in m.index and "median_iae_whole" in m.columns
        whole = float(m.loc["optimal_whole", "median_iae_whole"]) if has_whole else math.nan
        for _, r in sweep.iterrows():
            v = float(r["median_iae_post"])
            vw = float(r["median_iae_whole"]) if has_whole else math.nan
            multi = f"nmpc_multistart_N{int(r['N2'])}"
            vm = float(m.loc[multi, "median_iae_post"]) if multi in m.index else math.nan
            rows.append(
                {
                    "model": model,
                    "N2 = Nu": int(r["N2"]),
                    "IAE_post": v,
                    "/ limit": _ratio(v, lim),
                    "whole-run IAE": vw,
                    "/ whole-run limit": _ratio(vw, whole),
                    "multistart IAE_post": vm,
                }
            )
    return pd.DataFrame(rows)


def segment_table(yard: pd.DataFrame, model: str = "cstr") -> pd.DataFrame:
    """The CSTR's post-start-up IAE over all, the low (463 K) and the high (473 K)
    segments per controller, and each as a ratio to the limit's."""
    m = yard[(yard["model"] == model) & ~true_cells(yard["noise"])].set_index("controller")
    if "optimal" not in m.index:
        return pd.DataFrame()
    lim = m.loc["optimal"]
    rows = []
    for name, r in m.iterrows():
        row = {"controller": name}
        for col, label in (("median_iae_post", "all"), ("median_iae_post_low", "463 K"),
                           ("median_iae_post_high", "473 K")):  # fmt: skip
            row[f"IAE {label}"] = float(r[col])
            row[f"/ limit {label}"] = _ratio(float(r[col]), float(lim[col]))
        rows.append(row)
    return pd.DataFrame(rows)


BOUND_STEPS = {
    "lp": "LP",
    "cuts": "+ cuts",
    "obbt": "+ OBBT",
    "bnb": "+ B&B",
    "multistart": "multistart",
}


def bounds_lines(bounds: pd.DataFrame | None) -> list[str]:
    """How tight the limit is (``results/limit_bounds.csv``): per model and window the
    limit, the best certified lower bound and the gap, and each step's bound."""
    if bounds is None or bounds.empty:
        return []
    rows = []
    for (model, window), g in bounds.groupby(["model", "window"], sort=False):
        last = g.iloc[-1]
        row = {
            "model": model,
            "window": window,
            "limit (upper)": f"{float(last['upper']):.6g}",
            "starts": int(last["starts"]),
        }
        for step, label in BOUND_STEPS.items():
            if step == "multistart":
                continue
            hit = g[g["method"] == step]
            row[f"lower {label}"] = f"{float(hit['lower'].iloc[0]):.6g}" if len(hit) else ""
        cert = bool(last["certified"])
        row["gap"] = fmt(float(last["gap"])) if cert else "uncertified"
        rows.append(row)
    return [
        "How tight the limit is (`results/limit_bounds.csv`, method §10.4): on models 1–3 "
        "a certified lower bound of the true minimum from a convex relaxation (the input "
        "squares lifted, tangent cuts and secants, an LP solved by HiGHS, its dual value "
        "lowered by a rounding margin as the bound), tightened step by step; "
        "gap = (limit − lower) / lower. Model 4 and the CSTR have no bound: their limit "
        "is the best of the starts, uncertified.",
        "",
        markdown_table(pd.DataFrame(rows)),
        "",
    ]


# --- NMPC and the noise floor: the noisy runs against the minimum-variance floor, and IPOPT's
# record (solves, cap stops, CPU per step, the multistart NMPC against the local one)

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


def yardsticks_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """Adaptive NLGPC and GPC against two floors and the limit (``studies.yardsticks``)."""
    yard = read_input(Path(results_dir) / "yardsticks.csv")
    if yard is None:
        return ""
    sol = read_input(Path(results_dir) / "yardsticks_limit.csv")
    table = yard.copy()
    for floor in YARDSTICK_FLOORS:
        table[f"IAE / {floor} (10–90 %)"] = [_ratio_cell(r, floor) for _, r in yard.iterrows()]
    has_limit = "ratio_to_optimal" in yard.columns
    has_whole = "ratio_whole_to_optimal_whole" in yard.columns
    if has_whole:  # the headline, like for like: the whole run against the whole-run limit
        table[WHOLE_HEAD] = [
            _ratio_cell(r, "optimal_whole", "ratio_whole_to_") for _, r in yard.iterrows()
        ]
    if has_limit:
        table[POST_HEAD] = [_ratio_cell(r, "optimal") for _, r in yard.iterrows()]
    ht = horizon_table(yard) if has_limit else pd.DataFrame()
    st = segment_table(yard) if has_limit else pd.DataFrame()
    return render(
        "yardsticks.md.j2",
        findings=yardstick_findings(yard),
        nmpc=[*noise_floor_lines(yard), *solve_lines(yard)],
        limit=limit_lines(yard, sol) if has_limit else None,
        bounds=bounds_lines(read_input(Path(results_dir) / "limit_bounds.csv"))
        if has_limit
        else [],
        horizon=None if ht.empty else ht,
        segments=None if st.empty else st,
        table=table,
        columns=[
            "model",
            "noise_var",
            "controller",
            "seeds",
            "unstable_frac",
            "median_iae_post",
            *(f"IAE / {floor} (10–90 %)" for floor in YARDSTICK_FLOORS),
            *([WHOLE_HEAD] if has_whole else []),
            *([POST_HEAD] if has_limit else []),
        ],
        figures=[
            figure_lines(figures_dir, report_dir, "yardsticks", YARDSTICKS_CAPTION),
            figure_lines(figures_dir, report_dir, "yardsticks_limit", LIMIT_CAPTION),
        ],
    )
