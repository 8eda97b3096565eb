"""``results/ledger.csv``: the ledger A1–A19 and the analysis's choices X1–X4, every value
graded by its text (:data:`experiments.paper.grades.READINGS`, method §12.1).

    python -m experiments.studies.ledger_csv [--results results]   # make report runs it

One row per entry and value — the default and every option the multiverse runs
(:data:`experiments.studies.readings.SWITCHES`,
:data:`~experiments.claims.analysis.ANALYSIS_SWITCHES`)
— with the quote it rests on, its support grade, whether it is primary and on which
plants, and the override(s) that select it. REPORT.md's ledger section reads the file.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from ..app.entry import parse_command
from ..app.io import write_csv
from ..app.progress import stage
from ..paper.grades import DEFAULT_VALUE, READINGS, Reading
from ..paper.ledger import LEDGER, config_value
from .readings import primary_by_group, switch_of

LEDGER_CSV = "ledger.csv"  # results/<this>
LEDGER_COLUMNS = ("id", "value", "overrides", "quote", "support", "specific", "primary")
LEDGER_COLUMNS += ("primary_on",)


def _overrides(entry: str, value: str) -> str:
    """The command-line overrides that select ``value`` of ``entry`` (the default's keys at
    their defaults; an analysis choice: its option, which has no config key)."""
    if entry.startswith("X"):
        return f"analysis {entry} {value} (no config key)"
    if value == DEFAULT_VALUE:
        (a,) = [a for a in LEDGER if a.id == entry]
        return " ".join(f"{s.key}={config_value(s.default)}" for s in a.settings)
    sw = switch_of(entry, value)
    assert sw is not None
    where = [f"plants {', '.join(sw.plants)}"] if sw.plants is not None else []
    where += [f"{', '.join(sw.controllers)} only"] if sw.controllers is not None else []
    text = " ".join(f"{k}={config_value(v)}" for k, v in sw.settings)
    return text + (f" ({'; '.join(where)})" if where else "")


def primary_on(entry: str, values: tuple[Reading, ...]) -> dict[str, list[str]]:
    """``value → the plant groups it is primary on``
    (:func:`~experiments.studies.readings.primary_by_group`)."""
    by = primary_by_group(entry, values)
    return {r.value: [g for g, chosen in by.items() if r.value in chosen] for r in values}


def ledger_frame(readings: dict[str, tuple[Reading, ...]] = READINGS) -> pd.DataFrame:
    """``results/ledger.csv``'s rows, in the ledger's order (A1–A19, then X1–X4)."""
    rows = []
    for entry, values in readings.items():
        on = primary_on(entry, values)
        for r in values:
            rows.append(
                {
                    "id": entry,
                    "value": r.value,
                    "overrides": _overrides(entry, r.value),
                    "quote": r.quote,
                    "support": r.support,
                    "specific": r.specific,
                    "primary": bool(on[r.value]),
                    "primary_on": " and ".join(on[r.value]),
                }
            )
    return pd.DataFrame(rows, columns=list(LEDGER_COLUMNS))


def write_ledger(results_dir: Path) -> Path:
    """Write ``results_dir/ledger.csv`` (atomically, unchanged when equal); its path."""
    path = Path(results_dir) / LEDGER_CSV
    path.parent.mkdir(parents=True, exist_ok=True)
    write_csv(ledger_frame(), path)
    return path


def main(argv: Sequence[str] | None = None) -> None:
    """``python -m experiments.studies.ledger_csv``: write ``results/ledger.csv``."""
    a = parse_command(__doc__, argv, results="")
    with stage("ledger: grading the paper's sentences"):
        path = write_ledger(a.results)
    print(f"ledger -> {path}")


if __name__ == "__main__":
    from ..app.entry import command

    command(main)
