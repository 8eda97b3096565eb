"""The repository stands on its own and says current things about itself."""

from __future__ import annotations

import re
import subprocess
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def tracked() -> list[Path]:
    out = subprocess.run(
        ["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout
    return [ROOT / p for p in out.splitlines() if (ROOT / p).is_file()]


def text_files() -> list[Path]:
    exts = {".py", ".md", ".yaml", ".toml", ".cff", ".txt", ""}
    return [p for p in tracked() if p.suffix in exts and p.name != "requirements.lock"]


def test_no_stale_run_counts() -> None:
    """The paper runs are counted by code, never typed ("nine" was stale at 11 runs)."""
    for p in [*text_files(), ROOT / "Makefile", ROOT / ".ci" / "run"]:
        assert not re.search(r"\bnine (paper )?(runs|experiments)\b", p.read_text()), p


def test_make_clean_removes_every_cache() -> None:
    clean = next(line for line in (ROOT / "Makefile").read_text().splitlines() if "rm -rf" in line)
    for cache in (".venv", ".pytest_cache", ".ruff_cache", ".hypothesis", "outputs", "multirun"):
        assert cache in clean.replace("$(VENV)", ".venv"), cache


def test_pyproject_license_is_spdx_and_the_linter_is_pinned() -> None:
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert isinstance(meta["project"]["license"], str)  # a table is deprecated in setuptools
    ruff = [d for d in meta["project"]["optional-dependencies"]["test"] if d.startswith("ruff")]
    assert ruff and "==" in ruff[0]  # a new ruff release must not turn `make lint` red


def test_the_repository_cites_only_itself() -> None:
    """The method document is docs/method.md; the material it was written from is not shipped."""
    pattern = re.compile(
        "|".join([r"\.\./shared", "SPEC" + r"\.md", "SPEC" + " §", r"\bthe spec\b"])
    )
    offenders = [
        str(p.relative_to(ROOT))
        for p in [*text_files(), ROOT / "Makefile", ROOT / ".ci" / "run"]
        if pattern.search(p.read_text(encoding="utf-8"))
    ]
    assert offenders == []


def test_method_sections_cited_in_the_code_exist() -> None:
    method = (ROOT / "docs" / "method.md").read_text(encoding="utf-8")
    sections = set(re.findall(r"^#{2,3} (\d+(?:\.\d+)?)\.? ", method, flags=re.M))
    cited = set()
    for p in text_files():
        cited |= set(re.findall(r"method §(\d+(?:\.\d+)?)", p.read_text(encoding="utf-8")))
    assert cited and cited <= sections, sorted(cited - sections)
