"""The yardsticks' figures, from the yardsticks table alone: the paired ratios to the
floors (``figures/yardsticks``, :func:`draw`) and the horizon sweep against the limit
with, below it, the noisy runs against the noise floor (``figures/yardsticks_limit``,
:func:`draw_limit`)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..paper.style import bottom_legend, styled
from .yardsticks_limit import LIMIT, LIMIT_WHOLE, ZERO_IAE
from .yardsticks_runs import ADAPTIVE, DE_MODELS, FLOORS, HORIZONS, MULTISTART_HORIZONS, sweep_name

UNSTABLE = "unstable"  # the figure's label of an entry whose median ratio is inf
WITHIN = 1.1  # "within 10 % of the limit"


def plot_data(df: pd.DataFrame) -> pd.DataFrame:
    """What the floors' figure draws: one row per difference-equation model (the CSTR has
    no floor), floor, adaptive controller and noise setting with the median ratio, its
    10–90 % whiskers and a ``label`` that is ``"unstable"`` where the median is inf (more
    than half the seeds unstable)."""
    rows = []
    sel = df["controller"].isin(list(ADAPTIVE)) & df["model"].isin(DE_MODELS)
    for _, r in df[sel].iterrows():
        for floor in FLOORS:
            med = float(r[f"ratio_to_{floor}"])
            rows.append(
                {
                    "model": r["model"],
                    "floor": floor,
                    "controller": r["controller"],
                    "noise": bool(r["noise"]),
                    "seeds": int(r["seeds"]),
                    "unstable_frac": float(r["unstable_frac"]),
                    "median": med,
                    "q10": float(r[f"ratio_to_{floor}_q10"]),
                    "q90": float(r[f"ratio_to_{floor}_q90"]),
                    "label": UNSTABLE if math.isinf(med) else "",
                }
            )
    return pd.DataFrame(rows)


def draw(df: pd.DataFrame):  # type: ignore[no-untyped-def]  # matplotlib Figure
    """Rows = floor (NMPC, NLGPC with the true parameters), columns = model: per adaptive
    controller the median paired ratio with noise (filled, 10–90 % whiskers) and without
    (open); log y, a line at 1. An inf median is drawn at the top edge as a triangle and
    labelled "unstable" with its unstable fraction; an inf q90 whisker runs to the top."""
    import matplotlib.pyplot as plt

    data = plot_data(df)
    models = list(dict.fromkeys(data["model"]))
    finite = data[["median", "q10", "q90"]].to_numpy(dtype=float)
    finite = finite[np.isfinite(finite) & (finite > 0)]
    lo = min(0.5, float(finite.min()) / 1.15) if finite.size else 0.5
    hi = max(2.0, float(finite.max()) * 1.15) if finite.size else 2.0
    top = hi * 1.6  # where an unstable entry is drawn, above every finite one
    ctl = list(ADAPTIVE)
    colors = {
        "nlgpc_adaptive": "#1f4e9c",
        "gpc_adaptive": "#b2182b",
        "gpc_adaptive_lam1": "#e08214",
    }
    titles = {
        "nmpc_local": "IAE / IAE(NMPC, true model)",
        "nlgpc_fixed": "IAE / IAE(NLGPC, true θ)",
    }
    with styled():
        fig, axes = plt.subplots(
            len(FLOORS), len(models), figsize=(2.6 * len(models) + 0.6, 5.8), sharey=True,
            squeeze=False,
        )  # fmt: skip
        for i, floor in enumerate(FLOORS):
            for j, model in enumerate(models):
                ax = axes[i, j]
                ax.set_yscale("log")
                ax.axhline(1.0, color="0.3", lw=0.8, ls="--", zorder=1)
                for k, name in enumerate(ctl):
                    for noise, dx, fill in ((True, -0.14, True), (False, 0.14, False)):
                        sel = data[
                            (data["model"] == model)
                            & (data["floor"] == floor)
                            & (data["controller"] == name)
                            & (data["noise"] == noise)
                        ]
                        if sel.empty:
                            continue
                        r = sel.iloc[0]
                        x, c = k + dx, colors[name]
                        face = c if fill else "white"
                        if r["label"] == UNSTABLE:
                            ax.plot(x, top, "^", ms=6, color=c, mfc=face, clip_on=False, zorder=3)
                            ax.text(
                                x, top / 1.12, f"{UNSTABLE}\n{r['unstable_frac']:.0%}",
                                ha="center", va="top", fontsize=5.5, color=c, rotation=90,
                                gid="unstable",
                            )  # fmt: skip
                            continue
                        q10, q90 = r["q10"], min(r["q90"], top)
                        if noise and r["seeds"] > 1:
                            ax.plot([x, x], [q10, q90], color=c, lw=1.0, zorder=2)
                            if math.isinf(r["q90"]):
                                ax.plot(x, top, "^", ms=3, color=c, clip_on=False)
                        ax.plot(x, r["median"], "o", ms=5, color=c, mfc=face, zorder=3)
                ax.set_ylim(lo, top * 1.25)
                ax.set_xlim(-0.6, len(ctl) - 0.4)
                ax.set_xticks(range(len(ctl)))
                ax.set_xticklabels([ADAPTIVE[n] for n in ctl], fontsize=7, rotation=20)
                ax.grid(axis="x", visible=False)
                if i == 0:
                    ax.set_title(model)
                if j == 0:
                    ax.set_ylabel(titles[floor], fontsize=8)
        grey = {"color": "0.3", "ls": ""}
        handles = [
            plt.Line2D([], [], marker="o", label="noise σ²=1e-3: median, 10–90 % of seeds", **grey),
            plt.Line2D([], [], marker="o", mfc="white", label="no noise (one run)", **grey),
            plt.Line2D([], [], marker="^", label="unstable: median inf (% of seeds)", **grey),
            plt.Line2D([], [], ls="--", color="0.3", label="ratio 1: as good as the floor"),
        ]
        bottom_legend(fig, handles)
        n = int(data.loc[data["noise"], "seeds"].max()) if data["noise"].any() else 1
        fig.suptitle(
            "Yardsticks: adaptive controllers' post-start-up IAE over a floor "
            f"(paired per seed, {n} seeds)"
        )
        fig.subplots_adjust(left=0.09, right=0.985, top=0.9, bottom=0.15, wspace=0.08, hspace=0.35)
    return fig


LIMIT_COLORS = {
    "nlgpc_adaptive": "#1f4e9c",
    "nlgpc_fixed": "#6a9bd8",
    "gpc_adaptive": "#b2182b",
    "gpc_adaptive_lam1": "#e08214",
    "nmpc_local": "#1b7837",
}
MULTISTART_COLOR = "#762a83"  # the multistart NMPC's sweep
LIMIT_LABELS = {
    "nlgpc_adaptive": "NLGPC",
    "nlgpc_fixed": "NLGPC, true θ",
    "gpc_adaptive": "GPC λ=1e-4",
    "gpc_adaptive_lam1": "GPC λ=1",
    "nmpc_local": "NMPC, Table 1 horizons",
}


def horizon_data(df: pd.DataFrame) -> pd.DataFrame:
    """The horizon sweep's noise-free rows, one per model and N2: IAE and ratio to the limit."""
    sweep = [sweep_name(n) for n in HORIZONS]
    sel = df[(~df["noise"].astype(bool)) & df["controller"].isin(sweep)]
    return sel[["model", "controller", "N2", "median_iae_post", "ratio_to_optimal"]].reset_index(
        drop=True
    )


def within_horizon(df: pd.DataFrame, model: str) -> float:
    """The smallest N2 of the sweep at which NMPC's noise-free IAE is within 10 % of the
    limit on ``model`` (NaN if none is)."""
    h = horizon_data(df)
    h = h[(h["model"] == model) & (h["ratio_to_optimal"].astype(float) <= WITHIN)]
    return float(h["N2"].min()) if not h.empty else math.nan


def _limit_value(
    df: pd.DataFrame, model: str, name: str = LIMIT, col: str = "median_iae_post"
) -> float:
    """A limit's value (``col``) on ``model``, NaN if the table has no such row."""
    r = df[(df["model"] == model) & (df["controller"] == name)]
    return float(r[col].iloc[0]) if not r.empty else math.nan


def draw_limit(df: pd.DataFrame):  # type: ignore[no-untyped-def]  # matplotlib Figure
    """Top row, one panel per model: the noise-free post-start-up IAE against the horizon
    N2 of NMPC (N1 = 1, Nu = N2), the limit (black) with its +10 % line, and NLGPC
    (adaptive and with the true θ), GPC and NMPC at Table 1's horizons as horizontal
    lines; the right axis reads the same as a ratio to the limit. The CSTR panel has no
    NMPC: the IAE over all post-start-up samples and over the 463 K and 473 K segments.
    The multistart NMPC's sweep is drawn as open squares. Bottom row: with noise, each
    controller's post-start-up IAE over the noise floor (:mod:`nlgpc.floor`, the line at
    1), median and 10–90 % of the seeds; noisy NMPC on the true model is the achievable
    reference beside it."""
    import matplotlib.pyplot as plt

    models = list(dict.fromkeys(df["model"]))
    free = df[~df["noise"].astype(bool)]
    noisy = df[df["noise"].astype(bool)]
    with styled():
        fig, axes = plt.subplots(2, len(models), figsize=(2.7 * len(models) + 0.6, 6.6),
                                 squeeze=False)  # fmt: skip
        for j, model in enumerate(models):
            ax = axes[0, j]
            ax.set_yscale("log")
            lim = _limit_value(df, model)
            fm = free[free["model"] == model].set_index("controller")
            if model in DE_MODELS:
                _horizon_panel(ax, fm, lim, _limit_value(df, model, LIMIT_WHOLE))
            else:
                _segment_panel(ax, fm, model)
            ax.set_title(model)
            if j == 0:
                ax.set_ylabel("IAE_post, no noise")
            _noisy_panel(axes[1, j], noisy[noisy["model"] == model], j == 0)
        handles = [
            plt.Line2D([], [], color="k", lw=1.6, label="limit (optimal control)"),
            plt.Line2D([], [], color="k", lw=0.8, ls=":", label="limit + 10 %"),
            plt.Line2D([], [], color="0.45", lw=1.4, ls="-.",
                       label="whole-run limit: its post-start-up IAE"),
            plt.Line2D([], [], color=LIMIT_COLORS["nmpc_local"], marker="o", ms=4,
                       label="NMPC (local), N1 = 1, Nu = N2"),
            plt.Line2D([], [], color=MULTISTART_COLOR, marker="s", mfc="none", ms=4, ls="",
                       label="NMPC (multistart)"),
            plt.Line2D([], [], color="0.2", lw=1.6, ls="-",
                       label="bottom: noise floor (min. variance)"),
            *[plt.Line2D([], [], color=c, ls="--", lw=1.0, label=LIMIT_LABELS[k])
              for k, c in LIMIT_COLORS.items()],
        ]  # fmt: skip
        bottom_legend(fig, handles)
        fig.suptitle("The limit: full-horizon optimal control of the known plant, and how "
                     "far each controller is from it")  # fmt: skip
        fig.subplots_adjust(left=0.07, right=0.96, top=0.9, bottom=0.16, wspace=0.55,
                            hspace=0.45)  # fmt: skip
    return fig


def _ratio_axis(ax, lim: float) -> None:  # type: ignore[no-untyped-def]
    """A right axis that reads the IAE as a ratio to the limit (none for a zero limit)."""
    if math.isfinite(lim) and lim >= ZERO_IAE:
        sec = ax.secondary_yaxis("right", functions=(lambda v: v / lim, lambda r: r * lim))
        sec.set_ylabel("ratio to the limit", fontsize=7)
        sec.tick_params(labelsize=6.5)


def _zero_note(ax, lim: float) -> None:  # type: ignore[no-untyped-def]
    ax.text(0.5, 0.04, f"limit {lim:.1e} ≈ 0 (deadbeat):\nevery ratio is inf",
            transform=ax.transAxes, ha="center", va="bottom", fontsize=6.5, gid="zero")  # fmt: skip


def _horizon_panel(ax, fm: pd.DataFrame, lim: float, whole: float) -> None:  # type: ignore[no-untyped-def]
    """NMPC against N2, the limit and the other controllers as lines (:func:`draw_limit`)."""
    sweep = [sweep_name(n) for n in HORIZONS if sweep_name(n) in fm.index]
    n2 = fm.loc[sweep, "N2"].to_numpy(dtype=float)
    iae = fm.loc[sweep, "median_iae_post"].to_numpy(dtype=float)
    ax.set_xscale("log")
    ax.plot(n2, iae, "o-", color=LIMIT_COLORS["nmpc_local"], ms=4, lw=1.2, zorder=3)
    multi = [sweep_name(n, "multistart") for n in MULTISTART_HORIZONS]
    multi = [m for m in multi if m in fm.index]
    if multi:
        ms_iae = fm.loc[multi, "median_iae_post"].to_numpy(dtype=float)
        ax.plot(fm.loc[multi, "N2"].to_numpy(dtype=float), ms_iae, "s", color=MULTISTART_COLOR,
                mfc="none", ms=6, zorder=4)  # fmt: skip
    ax.set_xticks(list(HORIZONS))
    ax.set_xticklabels([str(h) for h in HORIZONS])
    ax.minorticks_off()
    ax.set_xlabel("NMPC horizon N2 (= Nu)", fontsize=7.5)
    vals = [v for v in iae if math.isfinite(v) and v > 0]
    for name, c in LIMIT_COLORS.items():
        if name in fm.index:
            v = float(fm.loc[name, "median_iae_post"])
            if math.isfinite(v) and v > 0:
                ax.axhline(v, color=c, ls="--", lw=1.0)
                vals.append(v)
            elif math.isinf(v):
                ax.text(
                    0.98, 0.98, f"{LIMIT_LABELS[name]}: unstable", color=c, fontsize=5.5,
                    ha="right", va="top", transform=ax.transAxes,
                )  # fmt: skip
    if math.isfinite(whole) and whole >= ZERO_IAE:
        ax.axhline(whole, color="0.45", lw=1.4, ls="-.")
        vals.append(whole)
    if math.isfinite(lim) and lim >= ZERO_IAE:
        ax.axhline(lim, color="k", lw=1.6)
        ax.axhline(WITHIN * lim, color="k", lw=0.8, ls=":")
        vals.append(lim)
        ax.set_ylim(min(vals) / 1.3, max(vals) * 1.6)
        _ratio_axis(ax, lim)
    else:
        ax.set_ylim(min(vals) / 3.0, max(vals) * 1.6)
        _zero_note(ax, lim)


def _segment_panel(ax, fm: pd.DataFrame, model: str) -> None:  # type: ignore[no-untyped-def]
    """The CSTR: IAE over all post-start-up samples, the low and the high segments."""
    cols = (("median_iae_post", "all"), ("median_iae_post_low", "low"),
            ("median_iae_post_high", "high"))  # fmt: skip
    lim = fm.loc[LIMIT] if LIMIT in fm.index else None
    for name in (LIMIT, *LIMIT_COLORS):
        if name not in fm.index:
            continue
        c = "k" if name == LIMIT else LIMIT_COLORS[name]
        ys = [float(fm.loc[name, col]) for col, _ in cols]
        mk = "s" if name == LIMIT else "o"
        ax.plot(range(len(cols)), ys, mk, color=c, ms=6 if name == LIMIT else 4,
                mfc="none" if name == LIMIT else c, zorder=3)  # fmt: skip
    labels = {"all": "all", "low": "463 K", "high": "473 K"} if model == "cstr" else {
        "all": "all", "low": "low w", "high": "high w"}  # fmt: skip
    from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

    ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xticks(range(len(cols)))
    ax.set_xticklabels([labels[k] for _, k in cols], fontsize=7)
    ax.set_xlim(-0.5, len(cols) - 0.5)
    ax.set_xlabel("post-start-up segments", fontsize=7.5)
    if lim is not None:
        for i, (col, _) in enumerate(cols):
            v = float(lim[col])
            ax.plot([i - 0.3, i + 0.3], [v, v], color="k", lw=1.6)
            ax.plot([i - 0.3, i + 0.3], [WITHIN * v, WITHIN * v], color="k", lw=0.8, ls=":")


def _noisy_panel(ax, nm: pd.DataFrame, first: bool) -> None:  # type: ignore[no-untyped-def]
    """With noise: the paired ratio to the noise floor, median and 10–90 % of the seeds."""
    ax.set_yscale("log")
    names = [n for n in LIMIT_COLORS if n in set(nm["controller"])]
    if nm.empty:
        ax.axis("off")
        ax.text(0.5, 0.5, "no noisy runs\n(the paper's CSTR has no noise)", ha="center",
                va="center", fontsize=7, transform=ax.transAxes)  # fmt: skip
        return
    r = nm.set_index("controller")
    cols = ["ratio_to_noise_floor", "ratio_to_noise_floor_q10", "ratio_to_noise_floor_q90"]
    fv = r[cols].to_numpy(dtype=float)
    fv = fv[np.isfinite(fv) & (fv > 0)]
    top = max(2.0, float(fv.max()) * 1.4) if fv.size else 2.0
    bottom = min(0.9, float(fv.min()) / 1.1) if fv.size else 0.9
    for k, name in enumerate(names):
        med, q10, q90 = (float(r.loc[name, c]) for c in cols)
        c = LIMIT_COLORS[name]
        if math.isinf(med):
            ax.plot(k, top, "^", color=c, ms=6, clip_on=False)
            ax.text(k, top / 1.15, UNSTABLE, color=c, fontsize=5.5, rotation=90, ha="center",
                    va="top", gid="unstable")  # fmt: skip
            continue
        ax.plot([k, k], [q10, min(q90, top)], color=c, lw=1.0)
        ax.plot(k, med, "o", color=c, ms=5)
    ax.axhline(1.0, color="0.2", lw=1.6)
    ax.set_ylim(bottom, top * 1.25)
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels([LIMIT_LABELS[n].replace(", ", "\n") for n in names], fontsize=6,
                       rotation=30)  # fmt: skip
    ax.set_xlim(-0.6, len(names) - 0.4)
    ax.grid(axis="x", visible=False)
    if first:
        ax.set_ylabel("IAE_post / noise floor, σ²=1e-3\n(median, 10–90 % of seeds)",
                      fontsize=7.5)  # fmt: skip
