"""The multiverse's figures, from ``results/multiverse.csv``'s rows alone: the verdict of
every claims row under every reading, and the specification curve of the headline
comparison."""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..claims.table import HEADLINE
from ..paper.style import save
from .readings import DEFAULT

_COLOURS = {
    "reproduced": "#4daf4a",
    "partly": "#ffcc33",
    "not reproduced": "#e41a1c",
    "finding: systematic": "#377eb8",
    "finding: holds": "#377eb8",
    "finding: not systematic": "#bbbbbb",
    "finding: does not hold": "#bbbbbb",
    "not testable": "#e0e0e0",
}


def _matplotlib_defaults(fn: Callable[..., None]) -> Callable[..., None]:
    """Draw with matplotlib's own defaults, whatever matplotlibrc the user has."""

    @functools.wraps(fn)
    def wrapped(*args: Any, **kwargs: Any) -> None:
        with plt.style.context("default", after_reset=True):
            fn(*args, **kwargs)

    return wrapped


@_matplotlib_defaults
def plot_grid(df: pd.DataFrame, path: Path) -> None:
    """Claims × options, colour = verdict; a flipped cell carries a black ×."""
    options = list(dict.fromkeys(zip(df["ledger"], df["option"], strict=True)))
    claims = list(dict.fromkeys(df["claim"]))
    base = df[df["default"].astype(bool)].set_index("claim")["verdict"]
    cell = df.set_index(["ledger", "option", "claim"])
    fig, ax = plt.subplots(figsize=(0.32 * len(options) + 2.5, 0.2 * len(claims) + 2.0))
    for j, (led, opt) in enumerate(options):
        for i, c in enumerate(claims):
            r = cell.loc[(led, opt, c)]
            ax.add_patch(plt.Rectangle((j, i), 1, 1, color=_COLOURS.get(r["verdict"], "white")))
            if r["verdict"] != base[c]:
                ax.text(j + 0.5, i + 0.5, "×", ha="center", va="center", fontsize=9)
            elif not bool(r["default"]) and not bool(r["applied"]):
                ax.text(j + 0.5, i + 0.5, "·", ha="center", va="center", fontsize=7, alpha=0.5)
    ax.set_xlim(0, len(options))
    ax.set_ylim(len(claims), 0)
    ax.set_xticks(np.arange(len(options)) + 0.5)
    ax.set_xticklabels(
        [o if o == DEFAULT else f"{led} {o}" for led, o in options], rotation=90, fontsize=6
    )
    ax.set_yticks(np.arange(len(claims)) + 0.5)
    ax.set_yticklabels(claims, fontsize=6)
    seeds = int(df["seeds"].iloc[0])
    ax.set_title(
        f"Verdicts under each reading ({seeds} seeds); × = differs from the default, "
        "· = switch reaches no run of the claim",
        fontsize=7,
    )
    shown = ["reproduced", "partly", "not reproduced", "finding: systematic", "not testable"]
    handles = [plt.Rectangle((0, 0), 1, 1, color=_COLOURS[v]) for v in shown]
    ax.legend(
        handles,
        ["reproduced", "partly", "not reproduced", "finding", "not testable"],
        fontsize=6,
        loc="upper left",
        bbox_to_anchor=(1.0, 1.0),
    )
    fig.tight_layout()
    save(fig, path.stem, path.parent)  # PNG and PDF, deterministic


@_matplotlib_defaults
def plot_spec_curve(df: pd.DataFrame, path: Path) -> None:
    """The headline ratio (C2d, C3d) over every specification, sorted, with q10–q90 bars."""
    d = df[df["claim"].isin(list(HEADLINE))].copy()
    d["median"] = d["median"].astype(float)
    d = d.sort_values("median").reset_index(drop=True)
    fig, ax = plt.subplots(figsize=(7.0, 3.4))
    for claim, marker in zip(HEADLINE, ("o", "s"), strict=True):
        s = d[d["claim"] == claim]
        err = np.vstack(
            [s["median"] - s["q10"].astype(float), s["q90"].astype(float) - s["median"]]
        )
        ax.errorbar(
            s.index,
            s["median"],
            yerr=err,
            fmt=marker,
            ms=3,
            lw=0.7,
            label=f"{HEADLINE[claim]} ({claim})",
        )
        dflt = s[s["default"].astype(bool)]
        ax.plot(dflt.index, dflt["median"], "k*", ms=8)
    ax.axhline(1.25, color="grey", ls="--", lw=0.8)
    ax.axhline(1.0, color="grey", ls=":", lw=0.8)
    ax.set_xlabel("specification (sorted by median); ★ = default reading")
    ax.set_ylabel("IAE_post ratio GPC(best λ) / NLGPC")
    ax.set_title(
        f"Headline comparison over {d['option'].nunique()} specifications "
        f"({int(d['seeds'].iloc[0])} seeds); dashed: claim threshold 1.25",
        fontsize=8,
    )
    ax.legend(fontsize=7)
    fig.tight_layout()
    save(fig, path.stem, path.parent)  # PNG and PDF, deterministic
