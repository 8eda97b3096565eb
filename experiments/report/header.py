"""REPORT.md's opening: the fixed header and the counts of what was run (``metrics.csv``)."""

from __future__ import annotations

import pandas as pd

from ..paper.registry import EXPERIMENTS

HEADER = """\
# Replication report: Katende & Jutan (1996), adaptive NLGPC vs adaptive GPC

This is the replication of E. Katende and A. Jutan, “Nonlinear Predictive Control of
Complex Processes”, *Ind. Eng. Chem. Res.* 1996: the adaptive nonlinear GPC (NLGPC) for
Hammerstein and bilinear processes, compared with Clarke's adaptive GPC on the paper's
difference-equation models and the adiabatic CSTR of Agarwal and Seborg. What was built,
and every place where the paper had to be read, is in `docs/method.md`; explanations
that the code cannot compute from `results/` are in `docs/discussion.md`, kept apart from
the findings here. Every number and every factual sentence below is computed from
`results/` by `experiments/report/build.py`; none is typed.
"""


def header_section(metrics: pd.DataFrame) -> str:
    """The fixed header and the counts of what was run, read from ``metrics``."""
    shown = [n for n in EXPERIMENTS if n in metrics.index]
    paper = [n for n in shown if EXPERIMENTS[n].figure is not None]
    return "\n".join(
        [
            HEADER,
            f"**Regenerate.** `make figures` runs the {len(shown)} registered experiments "
            f"({len(paper)} with a figure of the paper, {len(shown) - len(paper)} beside it), "
            "the GPC order selection, the claim checks and their sweeps "
            "(`python -m experiments.paper.reproduce`), draws `figures/` from the stored "
            "trajectories and configs and writes this file (`python -m experiments.report`). "
            "`make report` rewrites only this file from `results/`.",
            "",
            "**What does not depend on the machine's state.** Every run draws its noise from a "
            "numpy `Generator` seeded from the config: the same configuration gives the same "
            "numbers bit for bit. The figures are byte-identical when redrawn from the same "
            "CSVs, and this report has no timestamp: from unchanged `results/` it is the same "
            "file.",
            "",
        ]
    )
