"""REPORT.md, the replication report, generated from ``results/`` (no typed numbers).

    python -m experiments.report [--results results] [--figures figures] [--out REPORT.md]

Every table is read from the CSVs the experiments wrote (:data:`.inputs.INPUTS`), one
module per section of REPORT.md, in the order below. The prose quoting the paper is
fixed text. The ambiguity ledger comes from :mod:`experiments.paper.ledger`. The report
carries no timestamp: the same results give the same file.

The command refuses to write from a missing or incomplete input: every input is checked
first (:func:`.inputs.check_inputs`) and a missing, empty, garbage, truncated or
column-missing file is one line naming it, exit status 2, and REPORT.md left as it was.
:func:`build_report` itself (the library call) leaves out the section of an absent file,
for a results folder that holds only part of the results; a file that is there is always
validated.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from ..app.entry import command
from ..app.io import FIGURES, RESULTS, ROOT, write_text
from ..app.progress import stage
from ..paper.registry import EXPERIMENTS
from .causes import causes_section
from .disturbances import disturbances_section
from .figures import figure_section
from .findings import findings_section
from .inputs import check_inputs, read_metrics_input
from .ledger import ledger_section
from .multiverse import multiverse_section
from .sections import (
    claim_figures_section,
    claims_section,
    comparison_section,
    constraints_section,
    header_section,
    order_selection_section,
    summary_section,
    sweeps_section,
    timing_section,
)
from .tuning_map import tuning_map_section
from .verdicts import verdict_section
from .yardsticks import yardsticks_section

REPORT = ROOT / "REPORT.md"


def studies_section(results_dir: Path, figures_dir: Path, report_dir: Path) -> str:
    """Beyond the paper (method §10.1, ``make studies``): one section per study, each
    present only when its CSV is."""
    sections = (tuning_map_section, yardsticks_section, disturbances_section)
    return "\n".join(s for f in sections if (s := f(results_dir, figures_dir, report_dir)))


def build_report(
    results_dir: Path = RESULTS, figures_dir: Path = FIGURES, report_path: Path = REPORT
) -> str:
    """The text of REPORT.md from ``results_dir`` (figures linked relative to ``report_path``)."""
    results_dir, figures_dir = Path(results_dir), Path(figures_dir).resolve()
    report_dir = Path(report_path).resolve().parent
    metrics = read_metrics_input(results_dir)
    sections = [
        header_section(metrics),
        verdict_section(results_dir),
        claim_figures_section(results_dir, figures_dir, report_dir),
        summary_section(metrics, results_dir),
        "## The figures\n",
    ]
    for name in EXPERIMENTS:
        if name in metrics.index:
            sections.append(figure_section(name, results_dir, metrics, figures_dir, report_dir))
    sections += [
        comparison_section(figures_dir, report_dir),
        claims_section(results_dir),
        constraints_section(results_dir, figures_dir, report_dir),
        studies_section(results_dir, figures_dir, report_dir),
        causes_section(results_dir),
        multiverse_section(results_dir, figures_dir, report_dir),
        findings_section(results_dir),
        sweeps_section(results_dir),
        order_selection_section(results_dir),
        ledger_section(results_dir),
        timing_section(results_dir),
    ]
    return "\n".join(s for s in sections if s).rstrip() + "\n"


def write_report(
    results_dir: Path = RESULTS,
    figures_dir: Path = FIGURES,
    report_path: Path = REPORT,
    complete: bool = False,
) -> Path:
    """Write REPORT.md atomically; its path.

    ``complete``: first check that every input is there and whole (:func:`check_inputs`),
    raising :class:`~experiments.app.csvfile.BadFile` before anything is written.
    """
    if complete:
        check_inputs(results_dir)
    write_text(build_report(results_dir, figures_dir, report_path), Path(report_path))
    return Path(report_path)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=RESULTS, help="results folder to read")
    parser.add_argument("--figures", type=Path, default=FIGURES, help="figures folder to link")
    parser.add_argument("--out", type=Path, default=REPORT, help="report file to write")
    args = parser.parse_args(argv)
    check_inputs(args.results)  # a refusal first, its one line alone on stderr
    with stage(f"report: building {args.out}"):
        path = write_report(args.results, args.figures, args.out)
    print(f"report -> {path}")


def cli() -> None:
    """Console entry point ``nlgpc-report``: :func:`main`, a bad input one line and status 2."""
    command(main)


if __name__ == "__main__":
    command(main)
