"""The layout rules: data flows from a study to the claims and the report through
results/ only. (Modules are split by role, not by length: the line-count rule of
issue 17 is gone, as the style guide and issue 26 ask.)"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from experiments.app.io import ROOT

PACKAGES = ("app", "paper", "claims", "studies", "report", "checks")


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
    ev = _imports(ROOT / "experiments" / "claims" / "evidence.py")
    assert "experiments.claims.analysis" in ev


def _function_level_imports(path: Path) -> list[str]:
    """The project modules (``experiments``, ``nlgpc``, relative) ``path`` imports inside a
    function body, as ``line: module``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for fn in ast.walk(tree):
        if not isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        for node in ast.walk(fn):
            if isinstance(node, ast.ImportFrom):
                names = ["." * node.level + (node.module or "")]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            out += [
                f"{node.lineno}: {n}" for n in names if n.startswith((".", "experiments", "nlgpc"))
            ]
    return out


@pytest.mark.parametrize("package", ["claims", "studies", "paper"])
def test_project_modules_are_imported_at_module_level(package: str) -> None:
    """An import inside a function hides a cycle from the import graph (issue 26): the
    claims, the studies and the paper import every project module at the top."""
    found = {
        str(p.relative_to(ROOT)): _function_level_imports(p)
        for p in _modules(package)
        if _function_level_imports(p)
    }
    assert not found, found


def test_the_function_level_check_sees_a_local_import(tmp_path: Path) -> None:
    src = tmp_path / "m.py"
    src.write_text("import numpy\n\ndef f():\n    import math\n    from ..app import io\n")
    assert _function_level_imports(src) == ["5: ..app"]


# --- where config keys are read ---------------------------------------------------------------

GROUPS = ("plant", "controller", "estimator")


def config_reads(tree: ast.AST) -> set[str]:
    """Top-level config keys a module reads: ``cfg.<key>``, ``cfg["<key>"]``,
    ``<x>.config["<key>"]`` (a stored run's) and ``<name>.plant|controller|estimator.<key>``
    on a name that is not a built experiment."""
    keys: set[str] = set()
    called = {id(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call)}
    for node in ast.walk(tree):
        stored = isinstance(node, ast.Subscript) and isinstance(node.value, ast.Attribute)
        if stored and node.value.attr == "config" and isinstance(node.slice, ast.Constant):
            keys.add(str(node.slice.value))  # a stored run's config: run.config["controller"]
        on_cfg = isinstance(node, ast.Attribute | ast.Subscript) and isinstance(
            node.value, ast.Name
        )
        if on_cfg and node.value.id in ("cfg", "config"):
            if isinstance(node, ast.Attribute):
                keys.add(node.attr)
            elif isinstance(node.slice, ast.Constant):
                keys.add(str(node.slice.value))
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Attribute)
            and node.value.attr in GROUPS
            and isinstance(node.value.value, ast.Name)
            and node.value.value.id not in ("exp", "self", "cfg", "config")
            and id(node) not in called  # run.controller.upper(): a name, not a config
        ):
            keys.add(node.value.attr)
    return keys


def test_config_keys_are_read_in_the_app_layer_only() -> None:
    """Outside experiments/app a config is read through experiments.app.settings (a
    typed view) and changed through its with_seed / with_values; never key by key."""
    found = {}
    for path in sorted((ROOT / "experiments").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith("experiments/app/"):
            continue
        source = path.read_text(encoding="utf-8")
        keys = config_reads(ast.parse(source))
        if "OmegaConf.select(" in source or "OmegaConf.update(" in source:
            keys.add("OmegaConf.select/update")
        if keys:
            found[rel] = keys
    assert not found, f"config keys read outside experiments/app (use app.settings): {found}"


def test_the_reader_check_sees_each_way_of_reading_a_key() -> None:
    src = (
        "a = cfg.samples\nb = cfg['seed']\nc = run.controller.lam\nd = exp.plant.structure\n"
        "e = run.config['estimator']\nf = run.controller.upper()\n"
    )
    assert config_reads(ast.parse(src)) == {"samples", "seed", "controller", "estimator"}


def test_tests_are_arranged_by_layer() -> None:
    """Every test module lives under the layer it tests: ``tests/nlgpc`` (the library) or
    ``tests/experiments`` (the runners, claims, studies, report and checks); the whole
    regression is ``python -m experiments.checks.regression``, not a test module."""
    tests = ROOT / "tests"
    loose = sorted(p.name for p in tests.glob("test_*.py"))
    assert not loose, f"test modules outside a layer folder: {loose}"
    layers = {p.parent.name for p in tests.rglob("test_*.py")}
    assert layers == {"nlgpc", "experiments"}, layers
    # basenames stay unique: pytest imports both folders' modules by basename
    names = [p.name for p in tests.rglob("test_*.py")]
    assert len(names) == len(set(names))


# entry points: a console script's or `python -m`'s shim, whose one job is to call the app
ENTRY_POINTS = ("experiments/run.py", "experiments/plot.py", "experiments/app/cli.py")
SMALLEST = 40  # lines: a module shorter than this is a piece of some other module's role


def test_no_module_under_40_lines_but_entry_points() -> None:
    small = [
        str(p.relative_to(ROOT))
        for package in ("nlgpc", "experiments")
        for p in sorted((ROOT / package).rglob("*.py"))
        if p.name not in ("__init__.py", "__main__.py")
        and str(p.relative_to(ROOT)) not in ENTRY_POINTS
        and len(p.read_text(encoding="utf-8").splitlines()) < SMALLEST
    ]
    assert small == [], f"modules under {SMALLEST} lines (merge each into its role's module)"
    assert all((ROOT / e).exists() for e in ENTRY_POINTS)  # the exceptions are real files
