"""The band companion of a run: median and 10–90 % band over the seeds, the run over it.

:func:`draw_bands` draws ``<stem>_bands.png`` from ``results/bands/<name>.csv``: per
sample the median and the 10–90 % band of y and u over the seeds (the claims'
seeds, run as one batch), seed 0's own run drawn over it, and how many seeds left
the plant's envelope (:func:`experiments.paper.stored.band_facts`).
"""

from __future__ import annotations

import pandas as pd
from matplotlib.figure import Figure

from .draw import ABOVE, Trace, draw_run, time_axis, title
from .stored import Run, band_facts
from .style import LABELS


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
    t, step, x_label = time_axis(run)
    facts = band_facts(q)
    seed = f"seed {run.settings.seed}"
    y, u = run.data["y"].to_numpy(), run.data["u"].to_numpy()
    own = f"{seed} {LABELS[run.kind][2]}"
    trace = Trace(t, y, u, own, "k", 0.6, "k", 0.6, f"{seed} input", hold=False)
    return draw_run(
        [trace],
        (q["t"].to_numpy(dtype=float) * step, q["w"].to_numpy()),
        kind=run.kind,
        step=step,
        x_label=x_label,
        x_max=run.samples * step,
        title=f"{title(run)}: {facts.n_seeds} seeds",
        subtitle=band_subtitle(run, q),
        legend={**ABOVE, "ncols": 4, "fontsize": 7},
        bands=q,
        bounds=(run.u_bounds, "Fi") if run.kind == "cstr" else None,
        notes=[("u", 0.03, facts.sentence(), "band-note")],
        top=0.80,
    )
