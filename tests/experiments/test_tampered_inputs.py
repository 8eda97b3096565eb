"""Tampered inputs are refused by schema and by rule (issue 27, items 3 and 5).

Each case tampers one cell (a bad allowed value, a wrong count, a value that is not a
number), drops a column or cuts a trajectory short, in a copy of ``results/`` (or of a
run folder built from it), then runs one reader: the report, ``checks.compare``,
``checks.results``, the plot of a run folder or a sweep, the claim figures. Each must
refuse with exit status 2 (the plot's refusal: :class:`PlotError`) in ONE line naming
the file as given, the row and the column, before it writes anything. The shape
damage (empty, binary, cut mid-line) is :mod:`test_bad_results_files`'s; this module
reuses its runner.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pytest
from test_bad_results_files import _results_copy, refused_line

from experiments.app.io import RESULTS
from experiments.app.plot import PlotError, plot_dir


def _set(row: int, column: str, value: object) -> Callable[[Path], None]:
    """Write ``value`` into data row ``row`` (1-based, as the message counts) of ``column``."""

    def tamper(path: Path) -> None:
        df = pd.read_csv(path, keep_default_na=False, dtype=str)
        df.loc[row - 1, column] = str(value)
        df.to_csv(path, index=False)

    tamper.__name__ = f"{column}={value}"
    return tamper


def _drop(column: str) -> Callable[[Path], None]:
    def tamper(path: Path) -> None:
        pd.read_csv(path, keep_default_na=False, dtype=str).drop(columns=[column]).to_csv(
            path, index=False
        )

    tamper.__name__ = f"no-{column}"
    return tamper


def _cut(rows: int) -> Callable[[Path], None]:
    """Keep the header and the first ``rows`` rows (cut at a line end: whole lines)."""

    def tamper(path: Path) -> None:
        lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
        path.write_text("".join(lines[: rows + 1]), encoding="utf-8")

    tamper.__name__ = f"cut-{rows}"
    return tamper


ROW1 = "row 1 (line 2)"
# (command, file relative to the folder, the tampering, what the one line must hold)
CASES = [
    ("report", "claims.csv", _set(12, "verdict", "banana"), "row 12 (line 13), column verdict"),
    ("report", "claims.csv", _set(2, "n_pass", 201), "row 2 (line 3), column n_pass: 201 is more"),
    ("report", "claims.csv", _set(1, "n_pass", 2), f"{ROW1}, column n_pass: 2, but 1 of C1"),
    ("report", "claims.csv", _set(2, "n_pass", 24), "row 2 (line 3), column n_pass: 24, but 23"),
    ("report", "claims.csv", _set(2, "n", 199), "row 2 (line 3), column n: 199, but"),
    ("report", "claims.csv", _set(3, "n", "many"), "row 3 (line 4), column n: 'many'"),
    ("report", "claims.csv", _set(3, "counted", "maybe"), "column counted: 'maybe'"),
    ("report", "claims.csv", _set(5, "kind", "remark"), "row 5 (line 6), column kind"),
    ("report", "claims.csv", _drop("verdict"), "columns missing: verdict"),
    ("report", "claims_per_seed.csv", _set(7, "stable", "maybe"), "row 7 (line 8), column stable"),
    ("report", "claims_per_seed.csv", _set(7, "value", "n/a?"), "row 7 (line 8), column value"),
    ("report", "claims_by_level.csv", _set(1, "n_pass", 999), f"{ROW1}, column n_pass: 999"),
    ("report", "metrics.csv", _set(3, "status", "fine"), "row 3 (line 4), column status: 'fine'"),
    ("report", "metrics.csv", _set(3, "iae", "lots"), "row 3 (line 4), column iae: 'lots'"),
    ("report", "metrics.csv", _drop("status"), "columns missing: status"),
    ("report", "multiverse.csv", _set(2, "verdict", "banana"), "row 2 (line 3), column verdict"),
    ("report", "multiverse.csv", _set(2, "n_pass", 201), "row 2 (line 3), column n_pass: 201"),
    ("report", "run_statuses.csv", _set(1, "status", "fine"), f"{ROW1}, column status"),
    ("report", "run_statuses.csv", _set(1, "seeds", -5), f"{ROW1}, column seeds: -5 is below"),
    ("report", "causes.csv", _set(1, "status", "proven"), f"{ROW1}, column status: 'proven'"),
    ("report", "ledger.csv", _set(1, "support", "rumour"), f"{ROW1}, column support"),
    ("report", "gpc_tuning_map.csv", _set(4, "lam", "big"), "row 4 (line 5), column lam: 'big'"),
    ("report", "yardsticks.csv", _set(1, "noise", "maybe"), f"{ROW1}, column noise: 'maybe'"),
    ("report", "sweeps/c1_model1.csv", _set(9, "status_gpc", "meh"), "row 9 (line 10), column"),
    ("report", "trajectories/fig1.csv", _cut(100), "100 rows, but"),
    ("report", "trajectories/fig4.csv", _cut(2), "2 rows, but the run stopped at 3"),
    ("report", "trajectories/fig1.csv", _set(51, "y", "x"), "row 51 (line 52), column y: 'x'"),
    ("report", "trajectories/fig2.csv", _drop("u"), "columns missing: u"),
    ("report", "bands/fig1.csv", _set(5, "y_q10", "low"), "row 5 (line 6), column y_q10"),
    ("compare", "claims.csv", _set(12, "verdict", "banana"), "row 12 (line 13), column verdict"),
    ("compare", "claims.csv", _set(1, "n_pass", 2), f"{ROW1}, column n_pass: 2, but 1 of C1"),
    ("compare", "claims_per_seed.csv", _set(7, "value", "?"), "row 7 (line 8), column value"),
    ("compare", "metrics.csv", _set(3, "iae", "lots"), "row 3 (line 4), column iae: 'lots'"),
    ("results", "gpc_order_selection.csv", _set(2, "selected", "yes"), "row 2 (line 3), column"),
    ("results", "gpc_order_selection.csv", _set(2, "nA", 1.5), "column nA: 1.5 is not an integer"),
    ("results", "multiverse.csv", _set(2, "n_pass", 201), "row 2 (line 3), column n_pass: 201"),
    ("results", "sweeps/c2_model2.csv", _set(3, "status", "meh"), "row 3 (line 4), column status"),
]


@pytest.mark.parametrize(
    ("cmd", "rel", "tamper", "words"),
    CASES,
    ids=[f"{c}-{r}-{t.__name__}" for c, r, t, _ in CASES],
)
def test_a_tampered_results_file_is_refused_in_one_line_naming_row_and_column(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    cmd: str,
    rel: str,
    tamper: Callable[[Path], None],
    words: str,
) -> None:
    res, line = refused_line(tmp_path, capsys, monkeypatch, cmd, rel, tamper)
    assert line.startswith(f"error: {res / rel}: ") and words in line, line


def _run_folder(tmp: Path, name: str = "fig1") -> Path:
    """A run folder (trajectory.csv, metrics.csv, config.yaml) from the results' run."""
    d = tmp / "run"
    d.mkdir()
    shutil.copy(RESULTS / "trajectories" / f"{name}.csv", d / "trajectory.csv")
    shutil.copy(RESULTS / "configs" / f"{name}.yaml", d / "config.yaml")
    metrics = pd.read_csv(RESULTS / "metrics.csv", keep_default_na=False, dtype=str)
    metrics[metrics["name"] == name].to_csv(d / "metrics.csv", index=False)
    return d


PLOT_CASES = [
    ("trajectory.csv", _cut(150), "trajectory.csv: 150 rows, but"),
    ("trajectory.csv", _set(10, "u", "x"), "trajectory.csv: row 10 (line 11), column u: 'x'"),
    ("trajectory.csv", _drop("y"), "column(s) y missing"),
    ("metrics.csv", _set(1, "status", "fine"), f"metrics.csv: {ROW1}, column status: 'fine'"),
    ("summary.csv", _set(2, "status", "fine"), "summary.csv: row 2 (line 3), column status"),
    ("summary.csv", _set(2, "iae", "low"), "summary.csv: row 2 (line 3), column iae: 'low'"),
]


@pytest.mark.parametrize(
    ("rel", "tamper", "words"), PLOT_CASES, ids=[f"{r}-{t.__name__}" for r, t, _ in PLOT_CASES]
)
def test_a_tampered_run_or_sweep_is_not_plotted(
    tmp_path: Path, rel: str, tamper: Callable[[Path], None], words: str
) -> None:
    d = _run_folder(tmp_path)
    if rel == "summary.csv":  # a sweep: its summary names each job's metrics
        pd.DataFrame(
            {"seed": [0, 1, 2], "iae": [1.0, 2.0, 3.0], "status": ["ok", "ok", "unstable"]}
        ).to_csv(d / "summary.csv", index=False)
    tamper(d / rel)
    with pytest.raises(PlotError) as e:
        plot_dir(d, metric="iae")
    assert len(str(e.value).splitlines()) == 1 and words in str(e.value), str(e.value)
    assert not (d / "plot.png").exists()


def test_the_untampered_run_folder_is_plotted(tmp_path: Path) -> None:
    """The folder the cases above tamper is itself accepted (the cases test the tampering)."""
    d = _run_folder(tmp_path)
    assert [p.name for p in plot_dir(d)] == ["plot.png", "plot.pdf"]


CLAIM_FIGURE_CASES = [
    ("claims.csv", _set(12, "verdict", "banana"), "row 12 (line 13), column verdict"),
    ("claims.csv", _set(2, "n_pass", 24), "row 2 (line 3), column n_pass: 24, but 23"),
    ("claims_per_seed.csv", _set(7, "value", "?"), "row 7 (line 8), column value"),
    ("multiverse.csv", _set(2, "kind", "remark"), "row 2 (line 3), column kind"),
]


@pytest.mark.parametrize(
    ("rel", "tamper", "words"),
    CLAIM_FIGURE_CASES,
    ids=[f"{r}-{t.__name__}" for r, t, _ in CLAIM_FIGURE_CASES],
)
def test_the_claim_figures_refuse_a_tampered_input(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    rel: str,
    tamper: Callable[[Path], None],
    words: str,
) -> None:
    from experiments.app.entry import command
    from experiments.studies.claim_figures import draw_all

    res = _results_copy(tmp_path)
    figs = tmp_path / "figures"
    tamper(res / rel)
    with pytest.raises(SystemExit) as e:
        command(lambda: draw_all(res, figs))
    assert e.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and str(res / rel) in lines[0], lines
    assert not figs.exists()  # nothing drawn


def test_the_case_count_is_the_one_docs_data_gives() -> None:
    n = len(CASES) + len(PLOT_CASES) + len(CLAIM_FIGURE_CASES)
    text = " ".join((Path(__file__).parents[2] / "docs" / "data.md").read_text("utf-8").split())
    assert f"{n} tampered inputs" in text, n


def test_the_schemas_allowed_values_are_the_projects() -> None:
    """:mod:`experiments.app.tables` repeats the constants as literals (it imports nothing
    of the project): they must stay the project's."""
    from experiments.app import tables
    from experiments.app.sweep import FAILED_STATUSES
    from experiments.claims.verdict import FINDINGS, RULES, VERDICTS
    from experiments.paper.grades import GRADES
    from experiments.studies.causes import NOT_SHOWN, SHOWN, STATUSES
    from nlgpc.metrics import STATUSES as RUN_STATUSES

    assert (*VERDICTS, *FINDINGS) == tables.VERDICTS
    assert set(tables.RULES) == set(RULES)
    assert set(tables.RUN_STATUSES) == {*RUN_STATUSES, *FAILED_STATUSES}
    assert tables.GRADES == GRADES
    assert tables.CAUSE_STATUSES == STATUSES and tables.CAUSE_VERDICTS == (SHOWN, NOT_SHOWN)


def test_the_committed_results_meet_every_schema_and_rule() -> None:
    """No committed file is refused: every CSV of results/ meets its schema, the claims'
    counts agree, every trajectory is whole (the report's input check passes)."""
    from experiments.app.csvfile import read_csv
    from experiments.app.tables import schema_for
    from experiments.report.inputs import check_inputs

    files = [f for f in sorted(RESULTS.rglob("*.csv")) if schema_for(f) is not None]
    assert len(files) == len(list(RESULTS.rglob("*.csv")))  # every CSV has a schema
    for f in files:
        read_csv(f, rows=False)
    check_inputs(RESULTS)
