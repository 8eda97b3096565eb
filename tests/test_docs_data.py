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

import csv
import json
import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "data.md"

_TICKS = re.compile(r"`([^`]+)`")  # inline code may wrap onto the next line
_FILE_TOKEN = re.compile(r"^[\w.<>*{},/-]+\.(csv|json|yaml)$")


@dataclass(frozen=True)
class Section:
    """One level-2 section of the data dictionary."""

    heading: str
    body: str

    @property
    def patterns(self) -> list[re.Pattern[str]]:
        """The ``results/…`` paths and patterns its heading names, as regular expressions."""
        return [_path_regex(t) for t in _TICKS.findall(self.heading) if t.startswith("results/")]

    def covers(self, path: str) -> bool:
        """Whether the heading names ``path`` (relative to the repository, posix)."""
        return any(p.fullmatch(path) for p in self.patterns)


def _path_regex(token: str) -> re.Pattern[str]:
    """``results/bands/<name>.csv`` → a regex: ``<…>`` and ``*`` are one path part,
    ``{png,pdf}`` an alternation."""
    out = []
    for part in re.split(r"(<[^>]+>|\*|\{[^}]+\})", token):
        if part.startswith("<") or part == "*":
            out.append(r"[^/]+")
        elif part.startswith("{"):
            out.append("(?:" + "|".join(re.escape(a) for a in part[1:-1].split(",")) + ")")
        else:
            out.append(re.escape(part))
    return re.compile("".join(out))


def sections(text: str) -> list[Section]:
    """The level-2 sections of a markdown text (fenced code blocks are not headings)."""
    out: list[Section] = []
    heading, body, fenced = None, [], False
    for line in text.splitlines():
        if line.startswith("```"):
            fenced = not fenced
        if not fenced and line.startswith("## "):
            if heading is not None:
                out.append(Section(heading, "\n".join(body)))
            heading, body = line, []
        elif heading is not None:
            body.append(line)
    if heading is not None:
        out.append(Section(heading, "\n".join(body)))
    return out


def _names_other_files(line: str, path: str) -> bool:
    """A table row whose first cell names files in backticks, none of them ``path``."""
    if not line.lstrip().startswith("|"):
        return False
    first = line.strip().strip("|").split("|", 1)[0]
    files = [t for t in _TICKS.findall(first) if _FILE_TOKEN.match(t.strip())]
    name = path.rsplit("/", 1)[-1]
    return bool(files) and not any(
        _path_regex(f.strip().rsplit("/", 1)[-1]).fullmatch(name) for f in files
    )


def documented_names(section: Section, path: str) -> list[str]:
    """The names the section gives in backticks for the file ``path`` (see the module)."""
    lines = [ln for ln in section.body.splitlines() if not _names_other_files(ln, path)]
    names = []
    for span in _TICKS.findall("\n".join(lines)):
        names.append(span.strip())
        names += [p.strip() for p in span.split(",") if p.strip()]
    return names


def _is_documented(column: str, names: list[str]) -> bool:
    for name in names:
        if name == column:
            return True
        if "<" in name:
            pattern = re.sub(r"\\<[^>]*\\>|<[^>]*>", r"[A-Za-z0-9_.]+", re.escape(name))
            if re.fullmatch(pattern, column):
                return True
    return False


def columns_of(path: Path) -> list[str]:
    """The header of a CSV file, or the top-level keys of a JSON file (else none)."""
    if path.suffix == ".csv":
        with path.open(newline="", encoding="utf-8") as f:
            return next(csv.reader(f), [])
    if path.suffix == ".json":
        return list(json.loads(path.read_text(encoding="utf-8")))
    return []


def problems(doc: str, files: dict[str, list[str]]) -> list[str]:
    """What the data dictionary ``doc`` leaves out of ``files`` (path → its columns)."""
    secs = sections(doc)
    out = []
    for path, columns in files.items():
        found = [s for s in secs if s.covers(path)]
        if not found:
            out.append(f"{path}: no section of docs/data.md names it in its heading")
            continue
        if len(found) > 1:
            heads = "; ".join(s.heading for s in found)
            out.append(f"{path}: named by {len(found)} section headings ({heads})")
            continue
        names = documented_names(found[0], path)
        missing = [c for c in columns if not _is_documented(c, names)]
        if missing:
            out.append(f"{path}: columns not in its section {found[0].heading!r}: {missing}")
    return out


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
    assert _path_regex("results/bands/<name>.csv").fullmatch("results/bands/fig1.csv")
    assert not _path_regex("results/bands/<name>.csv").fullmatch("results/bands/x/fig1.csv")
    assert _path_regex("results/*.{csv,json}").fullmatch("results/p.json")
    assert not _path_regex("results/metrics.csv").fullmatch("results/metricsXcsv")
