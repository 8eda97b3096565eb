"""The band companion of a run: median and 10–90 % band over the seeds, the run over it.

:func:`draw_bands` draws ``<stem>_bands.png`` from ``results/bands/<name>.csv``: per
sample the median and the 10–90 % band of y and u over the seeds (the claims'
seeds, run as one batch), seed 0's own run drawn over it, and how many seeds left
the plant's envelope (:func:`experiments.paper.stored.band_facts`).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd
from matplotlib.figure import Figure

from .draw import draw_bounds, held, time_axis, title
from .stored import Run, band_facts
from .style import LABELS, STYLE


def band_subtitle(run: Run, q: pd.DataFrame) -> str:
    """Tuning, noise, the seeds and what the band is, in one line."""
    facts = band_facts(q)
    seeds = f"seeds 0–{facts.n_seeds - 1}" if facts.n_seeds > 1 else "seed 0"
    return (
        f"{run.tuning()}; {run.noise()}\n{seeds}: median and 10–90 % band, "
        f"seed {run.settings.seed} drawn over it"
    )


def draw_bands(run: Run, q: pd.DataFrame) -> Figure:
    """The band companion of ``run``: median and 10–90 % band of y and u, the run over it."""
    y_label, u_label, out_label = LABELS[run.kind]
    _, step, x_label = time_axis(run)
    t_b = q["t"].to_numpy(dtype=float) * step
    t, _, _ = time_axis(run)
    facts = band_facts(q)
    with plt.style.context(STYLE, after_reset=True):
        fig, (ax_y, ax_u) = plt.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": (3, 2)})
        w_t, w_h = held(t_b, q["w"].to_numpy(), step)
        ax_y.step(w_t, w_h, where="post", ls="--", lw=0.9, color="0.35", label="setpoint w")
        for ax, sig, color, own in (
            (ax_y, "y", "C0", out_label),
            (ax_u, "u", "C1", "input"),
        ):
            lo, mid, hi = (q[f"{sig}_q{k}"].to_numpy() for k in (10, 50, 90))
            ax.fill_between(
                t_b,
                lo,
                hi,
                step="post" if sig == "u" else None,
                color=color,
                alpha=0.25,
                lw=0,
                label="10–90 % of seeds",
            )
            ax.plot(
                t_b,
                mid,
                color=color,
                lw=0.9,
                ls=":",
                drawstyle="steps-post" if sig == "u" else "default",
                label="median",
            )
            ax.plot(
                t,
                run.data[sig].to_numpy(),
                color="k",
                lw=0.6,
                drawstyle="steps-post" if sig == "u" else "default",
                label=f"seed {run.settings.seed} {own}",
            )
        if run.kind == "cstr":
            draw_bounds(ax_u, run.u_bounds)
        ax_u.set_xlim(0, run.samples * step)
        ax_u.set_xlabel(x_label)
        ax_y.set_ylabel(y_label)
        ax_u.set_ylabel(u_label)
        handles, labels = ax_y.get_legend_handles_labels()
        ax_y.legend(
            handles,
            labels,
            loc="lower right",
            bbox_to_anchor=(1.0, 1.0),
            ncols=4,
            borderaxespad=0.2,
            fontsize=7,
        )
        ax_u.text(
            0.005,
            0.03,
            facts.sentence(),
            transform=ax_u.transAxes,
            fontsize=7,
            color="0.3",
            gid="band-note",
        )
        fig.suptitle(f"{title(run)}: {facts.n_seeds} seeds", x=0.5, y=0.985)
        fig.text(
            0.5, 0.945, band_subtitle(run, q), ha="center", va="top", fontsize=7.5, gid="subtitle"
        )
        fig.subplots_adjust(top=0.80)
    return fig
