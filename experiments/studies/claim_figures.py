"""Each claims row's evidence drawn: ``figures/claims/<claim>.png``, from committed CSVs alone.

    python -m experiments.studies.claim_figures [--results results] [--figures figures]
    # make report and make multiverse draw them (make figures does not: it stays fast)

One figure per row of ``results/claims.csv``:

- the ECDF over the row's runs of the statistic its criterion judges
  (``results/claims_per_seed.csv``), unstable or infinite runs counted in the legend
  and drawn at the right edge; the cut-off (``threshold_value``), the median and, when
  ``claims.csv`` has it, the smallest effect the row's test detects (``detectable``);
- below it, a strip of the row's verdict under every reading of the multiverse
  (``results/multiverse.csv``, the default first), coloured by verdict, a primary
  reading of the text (``results/ledger.csv``'s rule, method §12.1) marked ``*``.

A summary row has no per-run statistic of its own: its figure is the strip alone.
REPORT.md links each (:mod:`experiments.report.sections`).
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..app.csvfile import read_csv
from ..app.entry import parse_command
from ..app.io import FIGURES, RESULTS
from ..app.progress import progress
from ..app.rules import check_claims
from ..paper.grades import DEFAULT_VALUE
from ..paper.style import save
from .ledger_csv import ledger_frame
from .multiverse_figures import _COLOURS, _matplotlib_defaults

CLAIMS_DIR = "claims"  # figures/<this>/<claim>.png
DPI = 100


def figure_path(figures_dir: Path, claim: str) -> Path:
    """Where the figure of claims row ``claim`` is (``figures/claims/<claim>.png``)."""
    return Path(figures_dir) / CLAIMS_DIR / f"{claim}.png"


def ecdf(values: Sequence[float]) -> tuple[np.ndarray, np.ndarray, int]:
    """The empirical CDF of the finite ``values``: sorted x, F(x) = rank / n over every
    value (an infinite value counts in n, so the curve ends below 1 by their share), and
    how many are infinite. NaN values are left out."""
    v = np.asarray([x for x in values if not math.isnan(x)], dtype=float)
    finite = np.sort(v[np.isfinite(v)])
    n = v.size
    f = np.arange(1, finite.size + 1) / n if n else np.array([])
    return finite, f, int(n - finite.size)


def _primary_labels() -> set[tuple[str, str]]:
    lf = ledger_frame()
    return {(r.id, r.value) for r in lf.itertuples() if r.primary}


def _strip(ax: plt.Axes, mv: pd.DataFrame, claim: str, primary: set[tuple[str, str]]) -> None:
    rows = mv[mv["claim"] == claim]
    labels = []
    for j, r in enumerate(rows.itertuples()):
        ax.add_patch(plt.Rectangle((j, 0), 1, 1, color=_COLOURS.get(r.verdict, "white")))
        value = DEFAULT_VALUE if r.ledger == DEFAULT_VALUE else r.option
        entry_primary = (r.ledger, value) in primary
        default_row = r.ledger == DEFAULT_VALUE
        star = "*" if entry_primary else ""
        # a joint reading by its name alone (P1 …: its values are in multiverse.csv's option)
        option = str(r.option).partition("[")[0] if r.ledger == "joint" else r.option
        labels.append("default" if default_row else f"{r.ledger} {option}{star}")
        if not default_row and not bool(r.applied) and not str(r.ledger).startswith("X"):
            ax.text(j + 0.5, 0.5, "·", ha="center", va="center", fontsize=7, alpha=0.5)
    ax.set_xlim(0, max(len(labels), 1))
    ax.set_ylim(0, 1)
    ax.set_yticks([])
    ax.set_xticks(np.arange(len(labels)) + 0.5)
    ax.set_xticklabels(labels, rotation=90, fontsize=6)
    shown = [v for v in _COLOURS if v in set(rows["verdict"])]
    handles = [plt.Rectangle((0, 0), 1, 1, color=_COLOURS[v]) for v in shown]
    ax.legend(handles, shown, fontsize=6, ncol=len(shown) or 1, loc="lower left",
              bbox_to_anchor=(0, 1.02), frameon=False)  # fmt: skip


@_matplotlib_defaults
def plot_claim(
    row: pd.Series,
    values: pd.DataFrame,
    mv: pd.DataFrame | None,
    path: Path,
    primary: set[tuple[str, str]] | None = None,
) -> None:
    """Draw claims row ``row``'s figure to ``path`` (see the module docstring)."""
    primary = _primary_labels() if primary is None else primary
    has_values = not values.empty
    heights = [3.0, 1.0] if has_values else [1.0]
    fig, axes = plt.subplots(
        len(heights), 1, figsize=(8, 2.4 + sum(heights)), gridspec_kw={"height_ratios": heights}
    )
    axes = np.atleast_1d(axes)
    head = f"{row['claim']}: {row['verdict']} ({int(row['n_pass'])}/{int(row['n'])})"
    if isinstance(row.get("headline"), str) and row["headline"] != row["verdict"]:
        head += f"; headline {row['headline']}"
    if has_values:
        ax = axes[0]
        x, f, n_inf = ecdf(values["value"].astype(float).tolist())
        if x.size:
            ax.step(np.r_[x[0], x], np.r_[0.0, f], where="post", color="k", lw=1.2,
                    label=f"ECDF over {len(values)} runs")  # fmt: skip
            if x.size > 1 and x[0] > 0 and x[-1] / x[0] > 50:
                ax.set_xscale("log")
        if n_inf:
            ax.plot([], [], " ", label=f"{n_inf} unstable / infinite (not drawn)")
        cut = float(row.get("threshold_value", math.nan))
        if math.isfinite(cut):
            ax.axvline(cut, color="#e41a1c", ls="--", lw=1, label=f"cut-off {cut:.4g}")
        med = float(row.get("median", math.nan))
        if math.isfinite(med):
            ax.axvline(med, color="#377eb8", ls=":", lw=1, label=f"median {med:.4g}")
        det = float(row["detectable"]) if "detectable" in row.index else math.nan
        if math.isfinite(det):
            ax.axvline(det, color="#984ea3", ls="-.", lw=1, label=f"detectable {det:.4g}")
        ax.set_ylim(0, 1.02)
        ax.set_ylabel("fraction of runs")
        ax.set_xlabel(textwrap.shorten(str(row["metric"]), 110), fontsize=8)
        ax.legend(fontsize=7, loc="lower right")
        ax.grid(alpha=0.3)
        ax.set_title(head + f" — pass: {textwrap.shorten(str(row['threshold']), 60)}",
                     fontsize=9)  # fmt: skip
    else:
        fig.suptitle(head + " — summary of its counted rows", fontsize=9)
    strip_ax = axes[-1]
    if mv is not None and (mv["claim"] == row["claim"]).any():
        _strip(strip_ax, mv, str(row["claim"]), primary)
    else:
        strip_ax.set_axis_off()
        strip_ax.text(0.5, 0.5, "multiverse not run (make multiverse)", ha="center")
    # h_pad: room between the ECDF's axis label and the strip's legend above the strip
    fig.tight_layout(rect=(0, 0, 1, 1 if has_values else 0.9), h_pad=2.5)
    save(fig, path.stem, path.parent, formats=("png",), dpi=DPI, style=False)


def draw_all(results_dir: Path = RESULTS, figures_dir: Path = FIGURES) -> list[Path]:
    """Every claims row's figure from ``results_dir``'s CSVs; the paths written."""
    claims = read_csv(Path(results_dir) / "claims.csv")
    check_claims(Path(results_dir) / "claims.csv", Path(results_dir) / "claims_per_seed.csv")
    per = Path(results_dir) / "claims_per_seed.csv"
    per_seed = read_csv(per) if per.exists() else pd.DataFrame(columns=["claim", "value"])
    mvp = Path(results_dir) / "multiverse.csv"
    mv = read_csv(mvp) if mvp.exists() else None
    primary = _primary_labels()
    out = []
    for _, row in progress(list(claims.iterrows()), desc="claim figures"):
        path = figure_path(figures_dir, str(row["claim"]))
        plot_claim(row, per_seed[per_seed["claim"] == row["claim"]], mv, path, primary)
        out.append(path)
    return out


def main(argv: Sequence[str] | None = None) -> None:
    a = parse_command(__doc__, argv, results="", figures=True)
    paths = draw_all(a.results, a.figures)
    print(f"claim figures: {len(paths)} -> {Path(a.figures) / CLAIMS_DIR}")


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
