"""Every results file a command reads is validated on read (issue 18, item 2).

One case a row: the command, the file, what is wrong with it. Each must end with exit
status 2 and ONE line on stderr naming the file as given and what is wrong, before any
re-run or simulation; the report must leave REPORT.md as it was (not written, or not
changed). The commands run in-process through :func:`experiments.app.entry.command`,
as ``python -m`` runs them.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pytest

from experiments.app import csvfile
from experiments.app.csvfile import BadFile, read_csv
from experiments.app.entry import command
from experiments.app.io import RESULTS


def _empty(path: Path) -> None:
    path.write_text("", encoding="utf-8")


def _binary(path: Path) -> None:
    path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe")


def _prose(path: Path) -> None:
    path.write_text("this is not\na results file\n", encoding="utf-8")


def _cut_mid_line(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _cut_at_line(path: Path) -> None:
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    path.write_text("".join(lines[:4]), encoding="utf-8")


def _header_only(path: Path) -> None:
    path.write_text(path.read_text(encoding="utf-8").splitlines()[0] + "\n", encoding="utf-8")


def _ragged(path: Path) -> None:
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    lines.insert(2, "a,b\n")
    path.write_text("".join(lines), encoding="utf-8")


def _drop(column: str) -> Callable[[Path], None]:
    def drop(path: Path) -> None:
        pd.read_csv(path).drop(columns=[column]).to_csv(path, index=False)

    return drop


def _remove(path: Path) -> None:
    path.unlink()


def _bad_json(path: Path) -> None:
    path.write_text('{"first": 0, "n_seeds": ', encoding="utf-8")


# (command, file relative to results/, what is done to it, a word the line must hold)
CASES = [
    ("report", "claims.csv", _cut_at_line, "incomplete"),  # issue 18: a truncated claims.csv
    ("report", "claims.csv", _cut_mid_line, "truncated"),
    ("report", "constraints.csv", _remove, "missing"),  # issue 18: a missing constraints.csv
    ("report", "metrics.csv", _empty, "empty"),
    ("report", "metrics.csv", _binary, "UTF-8"),
    ("report", "metrics.csv", _cut_at_line, "incomplete"),
    ("report", "yardsticks.csv", _prose, "columns missing"),
    ("report", "causes.csv", _drop("verdict"), "verdict"),
    ("report", "multiverse.csv", _header_only, "no rows"),
    ("report", "gpc_tuning_map.csv", _ragged, "fields"),
    ("report", "sweeps/c2_model2.csv", _cut_mid_line, "truncated"),
    ("report", "trajectories/fig3.csv", _binary, "UTF-8"),
    ("report", "bands/fig1.csv", _drop("y_q90"), "y_q90"),
    ("report", "configs/fig1.yaml", _remove, "missing"),
    ("report", "configs/fig2.yaml", _prose, "not a run's config"),
    ("report", "configs/fig3.yaml", _binary, "YAML"),
    ("compare", "metrics.csv", _empty, "empty"),
    ("compare", "metrics.csv", _binary, "UTF-8"),
    ("compare", "metrics.csv", _prose, "columns missing"),
    ("compare", "metrics.csv", _cut_mid_line, "truncated"),
    ("compare", "claims.csv", _drop("verdict"), "verdict"),
    ("compare", "claims.csv", _ragged, "fields"),
    ("compare", "claims_seeds.json", _bad_json, "seeds record"),
    ("results", "gpc_order_selection.csv", _empty, "empty"),
    ("results", "gpc_order_selection.csv", _binary, "UTF-8"),
    ("results", "gpc_order_selection.csv", _drop("nB"), "nB"),
    ("results", "gpc_order_selection.csv", _cut_mid_line, "truncated"),
    ("results", "sweeps/c2_model2.csv", _prose, "none of"),
    ("results", "multiverse.csv", _ragged, "fields"),
    ("provenance", "sweeps/c2_model2.csv", _cut_mid_line, "truncated"),
    ("provenance", "sweeps/c7_plants.csv", _empty, "empty"),
    ("provenance", "provenance.json", _bad_json, "JSON"),
]


def _results_copy(tmp: Path) -> Path:
    res = tmp / "given" / "res"  # not called results/: the line must name it as given
    shutil.copytree(RESULTS, res)
    return res


def _run(cmd: str, res: Path, out: Path, monkeypatch: pytest.MonkeyPatch) -> int:
    """Run the command on the results folder ``res``; its exit status."""
    if cmd == "report":
        from experiments.report.build import main

        argv = ["--results", str(res), "--figures", str(res.parent / "figures"), "--out", str(out)]
    elif cmd == "compare":
        from experiments.checks.compare import main

        argv = ["--reference", str(res / "metrics.csv"), "--claims", str(res / "claims.csv")]
        monkeypatch.setattr("experiments.paper.reproduce.run_paper", _no_rerun)
    elif cmd == "results":
        from experiments.checks.results import main

        argv = ["--results", str(res), "--only", "order_selection", "sweeps", "multiverse"]
        monkeypatch.setattr("experiments.checks.results.check_product", _no_rerun)
    else:
        from experiments.app import provenance

        main = provenance.main
        argv = ["--check"]
        monkeypatch.setattr(provenance, "PROVENANCE", res / "provenance.json")
        monkeypatch.setattr(provenance.sweep_seeds, "__defaults__", (res / "sweeps",))
    with pytest.raises(SystemExit) as e:
        command(lambda: main(argv))
    return int(e.value.code)


def _no_rerun(*args: object, **kwargs: object) -> None:
    raise AssertionError("a bad input must be refused before any re-run")


def refused_line(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    cmd: str,
    rel: str,
    damage: Callable[[Path], None],
) -> tuple[Path, str]:
    """Damage ``rel`` in a copy of results/, run ``cmd`` on it: status 2, exactly one line
    on stderr, no traceback, the report not written. Returns the copy and that line."""
    res = _results_copy(tmp_path)
    out = tmp_path / "REPORT.md"
    out.write_text("the report before\n", encoding="utf-8")
    damage(res / rel)
    capsys.readouterr()
    assert _run(cmd, res, out, monkeypatch) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert out.read_text(encoding="utf-8") == "the report before\n"  # REPORT.md untouched
    return res, lines[0]


@pytest.mark.parametrize(
    ("cmd", "rel", "damage", "word"),
    CASES,
    ids=[f"{c}-{r}-{d.__name__.strip('_')}" for c, r, d, _ in CASES],
)
def test_a_bad_results_file_is_one_line_and_exit_2(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    cmd: str,
    rel: str,
    damage: Callable[[Path], None],
    word: str,
) -> None:
    res, line = refused_line(tmp_path, capsys, monkeypatch, cmd, rel, damage)
    assert str(res / rel) in line and word in line, line


def test_the_committed_results_pass_every_validation() -> None:
    """The checks above reject nothing the code writes: the committed folder is whole."""
    from experiments.checks.products import PRODUCTS
    from experiments.checks.results import validate
    from experiments.report.inputs import check_inputs

    check_inputs(RESULTS)
    validate(PRODUCTS, RESULTS)


def test_a_truncated_reference_counts_what_it_compared() -> None:
    """Issue 18 saw "64 of 21 values moved" on a truncated metrics.csv: the count of
    values moved can never exceed the values compared, and the rows only the re-run
    has are said."""
    from experiments.checks.diff import compare, n_compared, summary

    full = pd.read_csv(RESULTS / "metrics.csv")
    cut = full.head(3)
    table = compare(cut, full)
    n = n_compared(cut, full, "name")
    line = summary(table, "given/metrics.csv", n)
    moved = int(line.split(": ", 1)[1].split(" of ")[0])
    total = int(line.split(" of ")[1].split(" values")[0])
    assert moved == len(table) == len(full) - 3 and moved <= total == n
    assert f"{len(full) - 3} rows only in the re-run (not in given/metrics.csv)" in line
    assert line.startswith("given/metrics.csv: ")


def test_results_names_the_files_as_given_by_results(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from experiments.checks.results import main

    res = tmp_path / "elsewhere"
    res.mkdir()
    shutil.copy(RESULTS / "gpc_order_selection.csv", res / "gpc_order_selection.csv")
    assert main(["--only", "order_selection", "--results", str(res)]) == 0
    out = capsys.readouterr().out
    assert f"{res.as_posix()}/gpc_order_selection.csv: " in out
    assert "results/gpc_order_selection.csv" not in out


def test_a_file_read_again_is_its_new_text_and_each_frame_is_the_callers(tmp_path: Path) -> None:
    """The reader keeps what it parsed for the same text: a file rewritten in place (same
    size, same mtime) is its new text, a frame the caller changes is not the next one's,
    and a file made bad after a good read is refused."""
    path = tmp_path / "metrics.csv"
    shutil.copy(RESULTS / "metrics.csv", path)
    first = read_csv(path)
    stat = path.stat()
    text = path.read_text(encoding="utf-8")
    header, row, rest = text.split("\n", 2)
    at = max(i for i, c in enumerate(row) if c in "12345678")  # a digit of a number
    moved = "\n".join([header, row[:at] + str(int(row[at]) + 1) + row[at + 1 :], rest])
    assert len(moved) == len(text) and moved != text
    path.write_text(moved, encoding="utf-8")
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    again = read_csv(path)
    assert not again.equals(first)
    assert again.drop(index=0).equals(first.drop(index=0))
    again.iloc[0, 0] = "changed by the caller"
    assert read_csv(path).equals(read_csv(path)) and not read_csv(path).equals(again)
    path.write_text(text[: len(text) // 2], encoding="utf-8")
    with pytest.raises(BadFile, match=r"truncated|fields"):
        read_csv(path)


def test_a_file_over_the_bound_is_parsed_each_time_and_not_kept(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "metrics.csv"
    shutil.copy(RESULTS / "metrics.csv", path)
    monkeypatch.setattr(csvfile, "_KEPT_CHARS", 10)
    before = csvfile._parsed.cache_info()
    assert read_csv(path).equals(read_csv(path))
    after = csvfile._parsed.cache_info()
    assert (after.hits, after.misses) == (before.hits, before.misses)  # never asked
