"""The layout rules (issue 17): small modules (none over 400 lines in experiments/,
none over 550 in nlgpc/), and data that flows from a study to the claims and the
report through results/ only."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from experiments.app.io import ROOT

PACKAGES = ("app", "paper", "claims", "studies", "report", "checks")
MAX_LINES = 400
MAX_LIBRARY_LINES = 550  # nlgpc: a longer module only as one cohesive procedure


def _modules(package: str) -> list[Path]:
    return sorted((ROOT / "experiments" / package).rglob("*.py"))


def _imports(path: Path) -> set[str]:
    """The absolute module names ``path`` imports (relative imports resolved)."""
    parts = path.relative_to(ROOT).with_suffix("").parts
    pkg = parts[:-1]  # the package of a module, and of an __init__.py its own
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            base = pkg[: len(pkg) - node.level + 1] if node.level else ()
            name = ".".join((*base, *(node.module.split(".") if node.module else ())))
            out.add(name)
            out.update(f"{name}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


@pytest.mark.parametrize("package", PACKAGES)
def test_no_module_is_over_400_lines(package: str) -> None:
    long = {
        str(p.relative_to(ROOT)): n
        for p in _modules(package)
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES
    }
    assert not long, long


def test_no_library_module_is_over_550_lines() -> None:
    long = {
        str(p.relative_to(ROOT)): n
        for p in sorted((ROOT / "nlgpc").rglob("*.py"))
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LIBRARY_LINES
    }
    assert not long, long


@pytest.mark.parametrize("package", ["claims", "report"])
def test_the_claims_and_the_report_import_no_study(package: str) -> None:
    """They read a study's product from results/ (claims/inputs.py, the report's
    sections), never its code."""
    bad = {
        str(p.relative_to(ROOT)): sorted(i for i in _imports(p) if "experiments.studies" in i)
        for p in _modules(package)
    }
    assert not {k: v for k, v in bad.items() if v}


def test_no_study_imports_the_report() -> None:
    """A study writes its CSV and figures; REPORT.md's sections live in report/."""
    bad = {
        str(p.relative_to(ROOT)): sorted(i for i in _imports(p) if "experiments.report" in i)
        for p in _modules("studies")
    }
    assert not {k: v for k, v in bad.items() if v}


def test_the_import_check_sees_relative_imports() -> None:
    """The checks above would pass vacuously if relative imports were not resolved."""
    mv = _imports(ROOT / "experiments" / "studies" / "multiverse.py")
    assert "experiments.claims.evaluate" in mv and "experiments.studies.readings" in mv
    ev = _imports(ROOT / "experiments" / "claims" / "evidence" / "common.py")
    assert "experiments.claims.analysis" in ev
