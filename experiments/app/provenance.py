"""What produced ``results/``: ``results/provenance.json``.

    python -m experiments.app.provenance [--check]

Records Python (version, implementation), the platform (system, machine), the installed
version of every run-time dependency of nlgpc (recursively), the SHA-256 of
``requirements.lock``, each paper run's overrides, config hash and seeds, and the seeds of
each claim sweep in ``results/sweeps/``. Nothing depends on the time or the commit, so
``make figures`` rewrites it byte for byte; the commit is ``git log -1 --
results/provenance.json``. ``--check`` lists what differs from the committed record.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import platform
import sys
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf
from packaging.requirements import Requirement

from ..paper.registry import EXPERIMENTS
from .compose import compose_config
from .csvfile import BadFile, read_csv
from .io import RESULTS, ROOT, write_text
from .sweep import config_hash

PROVENANCE = RESULTS / "provenance.json"
DISTRIBUTION = "nlgpc"


def _canonical(name: str) -> str:
    return name.lower().replace("_", "-").replace(".", "-")


def runtime_packages(dist: str = DISTRIBUTION) -> dict[str, str]:
    """Installed versions of ``dist``'s run-time dependencies, followed recursively."""
    versions: dict[str, str] = {}
    todo = [_requirements(dist)]
    while todo:
        for req in todo.pop():
            name = _canonical(req.name)
            if name in versions:
                continue
            try:
                versions[name] = metadata.version(req.name)
            except metadata.PackageNotFoundError:
                versions[name] = "(not installed)"
                continue
            todo.append(_requirements(req.name))
    return dict(sorted(versions.items()))


def _requirements(dist: str) -> list[Requirement]:
    """The requirements of an installed distribution that apply here (no extras)."""
    try:
        raw = metadata.requires(dist) or []
    except metadata.PackageNotFoundError:
        raw = _pyproject_dependencies() if dist == DISTRIBUTION else []
    reqs = [Requirement(r) for r in raw]
    return [r for r in reqs if r.marker is None or r.marker.evaluate({"extra": ""})]


def _pyproject_dependencies() -> list[str]:
    import tomllib

    with open(ROOT / "pyproject.toml", "rb") as f:
        return list(tomllib.load(f)["project"]["dependencies"])


def environment() -> dict[str, Any]:
    """Python, platform, packages and the lock file's hash."""
    lock = ROOT / "requirements.lock"
    return {
        "python": platform.python_version(),
        "implementation": platform.python_implementation(),
        "platform": f"{platform.system()}-{platform.machine()}",
        "packages": runtime_packages(),
        "requirements_lock_sha256": (
            hashlib.sha256(lock.read_bytes()).hexdigest() if lock.is_file() else None
        ),
    }


def paper_runs() -> dict[str, dict[str, Any]]:
    """Each paper run (``paper.registry.EXPERIMENTS``): overrides, config hash, seeds."""
    runs = {}
    for name in EXPERIMENTS:
        overrides = [f"experiment={name}"]
        cfg = compose_config(overrides)
        runs[name] = {
            "overrides": overrides,
            "config_sha256": config_hash(cfg),
            "seeds": seed_keys(OmegaConf.to_container(cfg, resolve=True)),
        }
    return runs


def seed_keys(node: Any, prefix: str = "") -> dict[str, Any]:
    """Every key of a config whose name holds "seed", by dotted path: ``{"seed": 0, …}``."""
    out: dict[str, Any] = {}
    if isinstance(node, dict):
        for k, v in node.items():
            path = f"{prefix}{k}"
            if "seed" in str(k).lower() and not isinstance(v, dict):
                out[path] = v
            else:
                out.update(seed_keys(v, f"{path}."))
    return out


def sweep_seeds(folder: Path = RESULTS / "sweeps") -> dict[str, dict[str, Any]]:
    """The seeds and row count of every claim sweep file that has a ``seed`` column."""
    out = {}
    for path in sorted(Path(folder).glob("*.csv")):
        df = read_csv(path, rows=False)  # a bad file: one line naming it (BadFile)
        if "seed" in df.columns:
            seeds = sorted({int(s) for s in df["seed"].dropna()})
            out[path.name] = {"seeds": _ranges(seeds), "rows": len(df)}
    return out


def _ranges(values: Sequence[int]) -> str:
    """``[0, 1, 2, 5]`` → ``"0-2,5"``."""
    parts: list[str] = []
    for v in values:
        if parts and v == int(parts[-1].split("-")[-1]) + 1:
            parts[-1] = f"{parts[-1].split('-')[0]}-{v}"
        else:
            parts.append(str(v))
    return ",".join(parts)


def provenance() -> dict[str, Any]:
    """The whole record (see the module's docstring)."""
    return {
        "about": "what produced results/: see experiments/app/provenance.py; the commit is "
        "git log -1 -- results/provenance.json",
        "environment": environment(),
        "paper_runs": paper_runs(),
        "claim_sweeps": sweep_seeds(),
    }


def render(record: dict[str, Any]) -> str:
    """Stable JSON text: sorted keys, two-space indent, final newline."""
    return json.dumps(record, indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def write_provenance(path: Path = PROVENANCE) -> Path:
    """Write ``results/provenance.json`` (atomically); return its path."""
    write_text(render(provenance()), path)
    return path


def differences(old: Any, new: Any, prefix: str = "") -> list[str]:
    """``key: old -> new`` for every leaf that differs between two records."""
    if isinstance(old, dict) and isinstance(new, dict):
        return [
            line
            for k in sorted(set(old) | set(new))
            for line in differences(old.get(k), new.get(k), f"{prefix}{k}.")
        ]
    return [] if old == new else [f"{prefix.rstrip('.')}: {old} -> {new}"]


def read_record(path: Path = PROVENANCE) -> dict[str, Any]:
    """The committed record at ``path``; :class:`BadFile` if it is not a JSON object."""
    try:
        record = json.loads(Path(path).read_text("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise BadFile(path, f"not a JSON record: {e}") from None
    if not isinstance(record, dict):
        raise BadFile(path, f"not a JSON record: a {type(record).__name__}, not an object")
    return record


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--check", action="store_true", help="compare with the committed record, write nothing"
    )
    args = parser.parse_args(argv)
    if not args.check:
        print(f"provenance -> {write_provenance().relative_to(ROOT)}")
        return 0
    if not PROVENANCE.is_file():
        print(f"error: no {PROVENANCE.relative_to(ROOT)}: run `make results`", file=sys.stderr)
        return 1
    diff = differences(read_record(PROVENANCE), provenance())
    for line in diff:
        print(line)
    print(f"provenance: {len(diff)} differences from {PROVENANCE.relative_to(ROOT)}")
    return 1 if diff else 0


if __name__ == "__main__":
    from .entry import command

    command(main)
