"""docs/data.md documents every committed file of results/, column by column.

The rule the tests enforce:

- every file that ``git ls-files results`` lists matches exactly one level-2 section
  (``## …``) of docs/data.md: the section whose heading names it in backticks, as a
  path (``results/constraints.csv``) or a pattern (``results/bands/<name>.csv``,
  ``results/sweeps/*.csv``; ``<…>`` and ``*`` stand for one path component or part);
- every column of a committed CSV (its header line) appears in backticks in that
  section, either alone (`` `iae_post` ``), in a comma-separated list
  (`` `seed, unstable, …` ``) or as a pattern (`` `yhat_<i>` ``). Table rows of the
  section that name *other* files in their first cell (the per-file rows of the
  sweep tables) do not count for this file;
- every top-level key of a committed JSON file appears in backticks in its section.
"""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "data.md"
TICKS = re.compile(r"`([^`]+)`")  # inline code may wrap onto the next line
FILE = re.compile(r"[\w.<>*{},/-]+\.(csv|json|yaml)")


def sections(doc: str) -> list[tuple[str, str]]:
    """``(heading, body)`` of each level-2 section; fenced code blocks are not headings."""
    parts = re.split(r"^(## .*)$", re.sub(r"^```.*?^```", "", doc, flags=re.M | re.S), flags=re.M)
    return list(zip(parts[1::2], parts[2::2], strict=True))


def path_regex(token: str) -> re.Pattern[str]:
    """``<…>`` and ``*`` stand for one path part (or a part of one), ``{a,b}`` for either."""

    def alts(m: re.Match[str]) -> str:
        return "(?:" + "|".join(map(re.escape, m[1].split(","))) + ")"

    rx = re.sub(r"\\\{(.*?)\\\}", alts, re.escape(token))  # {csv,json} escaped as \{csv,json\}
    return re.compile(re.sub(r"<[^>]*>|\\\*", "[^/]+", rx))


def documented(body: str, path: str) -> list[str]:
    """Every backticked name of ``body``, lists split at commas, without the table rows whose
    first cell names other files than ``path`` (the per-file rows of the sweep tables)."""
    name = path.rsplit("/", 1)[-1]

    def other(line: str) -> bool:
        cell = line.strip().strip("|").split("|", 1)[0] if line.lstrip().startswith("|") else ""
        files = [
            t.strip().rsplit("/", 1)[-1] for t in TICKS.findall(cell) if FILE.fullmatch(t.strip())
        ]
        return bool(files) and not any(path_regex(f).fullmatch(name) for f in files)

    text = "\n".join(ln for ln in body.splitlines() if not other(ln))
    return [n.strip() for t in TICKS.findall(text) for n in [t, *t.split(",")] if n.strip()]


def problems(doc: str, files: dict[str, list[str]]) -> list[str]:
    """What the data dictionary ``doc`` leaves out of ``files`` (path → its columns)."""
    out = []
    for path, columns in files.items():
        found = [
            (h, b)
            for h, b in sections(doc)
            if any(
                path_regex(t).fullmatch(path) for t in TICKS.findall(h) if t.startswith("results/")
            )
        ]
        if len(found) != 1:
            heads = "; ".join(h for h, _ in found)
            out.append(
                f"{path}: named by {len(found)} section headings ({heads})"
                if found
                else f"{path}: no section of docs/data.md names it in its heading"
            )
            continue
        names = documented(found[0][1], path)
        patterns = [re.sub(r"<[^>]*>", "[A-Za-z0-9_.]+", re.escape(n)) for n in names if "<" in n]
        missing = [
            c for c in columns if c not in names and not any(re.fullmatch(p, c) for p in patterns)
        ]
        if missing:
            out.append(f"{path}: columns not in its section {found[0][0]!r}: {missing}")
    return out


def columns_of(path: Path) -> list[str]:
    """The header of a CSV file, or the top-level keys of a JSON file (else none)."""
    if path.suffix == ".csv":
        return list(pd.read_csv(path, nrows=0).columns)
    return list(json.loads(path.read_text(encoding="utf-8"))) if path.suffix == ".json" else []


def committed_results() -> list[str]:
    """Every file of results/ that git tracks (paths relative to the repository)."""
    out = subprocess.run(
        ["git", "ls-files", "results"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout
    return [p for p in out.splitlines() if (ROOT / p).is_file()]


def test_every_committed_results_file_and_column_is_documented() -> None:
    paths = committed_results()
    assert any(p.startswith("results/sweeps/") for p in paths)  # the listing works
    files = {p: columns_of(ROOT / p) for p in paths}
    assert problems(DOC.read_text(encoding="utf-8"), files) == []


# --- the checker itself can fail ---------------------------------------------------------

TOY = """# Data dictionary

Intro naming `results/a.csv` outside any heading, which does not count.

## (a) `results/a.csv`

| column | meaning |
|---|---|
| `x` | one |
| `y_<k>` | per k |

## (b) Tables `results/t/*.csv`

Common columns (`seed, iae`).

| file | extra columns |
|---|---|
| `one.csv` | `alpha` |
| `two.csv`, `three.csv` | `beta` |

## (c) `results/s.json`

Keys `first`, `n`.
"""


@pytest.mark.parametrize(
    ("files", "expected"),
    [
        ({"results/a.csv": ["x", "y_1", "y_22"]}, []),
        ({"results/a.csv": ["x", "z"]}, ["results/a.csv: columns not in its section"]),
        ({"results/b.csv": ["x"]}, ["results/b.csv: no section"]),
        ({"results/t/one.csv": ["seed", "iae", "alpha"]}, []),
        ({"results/t/three.csv": ["seed", "beta"]}, []),
        # beta is documented only on the row of two.csv and three.csv, not on one.csv's
        ({"results/t/one.csv": ["seed", "beta"]}, ["results/t/one.csv: columns not in"]),
        ({"results/s.json": ["first", "n"]}, []),
        ({"results/s.json": ["first", "last"]}, ["results/s.json: columns not in"]),
    ],
)
def test_the_checker_finds_what_is_missing(
    files: dict[str, list[str]], expected: list[str]
) -> None:
    found = problems(TOY, files)
    assert len(found) == len(expected), found
    for got, want in zip(found, expected, strict=True):
        assert got.startswith(want), got


def test_a_file_named_by_two_headings_is_ambiguous() -> None:
    doc = TOY + "\n## (d) Again `results/a.csv`\n\n`x`\n"
    (msg,) = problems(doc, {"results/a.csv": ["x"]})
    assert "named by 2 section headings" in msg


def test_path_patterns() -> None:
    assert path_regex("results/bands/<name>.csv").fullmatch("results/bands/fig1.csv")
    assert not path_regex("results/bands/<name>.csv").fullmatch("results/bands/x/fig1.csv")
    assert path_regex("results/*.{csv,json}").fullmatch("results/p.json")
    assert not path_regex("results/metrics.csv").fullmatch("results/metricsXcsv")


def test_a_fenced_heading_is_not_a_section() -> None:
    doc = TOY + "\n```sh\n## `results/b.csv` (a shell comment)\n```\n"
    assert problems(doc, {"results/b.csv": []})[0].startswith("results/b.csv: no section")
