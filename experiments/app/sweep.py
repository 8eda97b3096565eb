"""Resumable sweeps: a job directory is complete only when its marker says so.

A job's marker, ``.complete.json``, written last and atomically by the sweep callback,
holds the SHA-256 of the job's resolved config and of every output file. A sweep run again
into its ``hydra.sweep.dir`` skips a job (:func:`reuse`) whose marker has this config's
hash and whose files still have theirs; a valid marker of another config is left alone
unless ``NLGPC_OVERWRITE=1``; otherwise the stale marker goes and the job runs again. So an
interrupted, failed or edited job is redone, and nothing half-written counts as complete.
"""

from __future__ import annotations

import hashlib
import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd
import yaml
from omegaconf import DictConfig, OmegaConf

from .io import write_text
from .locks import OVERWRITE_ENV, overwrite

MARKER = ".complete.json"  # written last: the job's outputs are complete
REUSED = ".reused"  # present while the job's outputs are those of an earlier invocation
JOB = ".job.json"  # written when the job starts: its number and overrides
SWEEP_JOBS = ".sweep.json"  # at a sweep's root, when it starts: every job's number and overrides
METRICS = "metrics.csv"
ERROR = "error.txt"  # a sweep job refused by validation leaves its one-line reason here
# metrics.csv ``status`` values of a job that ran but failed: redone on resume, never reused
FAILED_STATUSES = frozenset({"failed", "error"})


def config_hash(cfg: DictConfig | Mapping[str, Any]) -> str:
    """SHA-256 of the resolved config as YAML (the ``hydra`` node, if any, left out).

    ``plot`` is hashed as ``false`` whatever its value: it says how a run is shown,
    not what it computes, so a sweep run again with ``plot=true`` reuses its complete
    jobs (and draws the sweep). For a run without ``plot=true`` the hash is the
    SHA-256 of the ``config.yaml`` it writes (tests/experiments/test_provenance.py).
    """
    node = OmegaConf.create(cfg) if not isinstance(cfg, DictConfig) else cfg
    container = OmegaConf.to_container(node, resolve=True)
    assert isinstance(container, dict)
    container.pop("hydra", None)
    if "plot" in container:
        container["plot"] = False
    text = OmegaConf.to_yaml(OmegaConf.create(container))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def file_hash(path: Path) -> str:
    """SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def output_files(job_dir: Path) -> list[Path]:
    """The job's outputs: its top-level files, without hidden files and logs."""
    return sorted(
        p
        for p in Path(job_dir).iterdir()
        if p.is_file() and not p.name.startswith(".") and p.suffix != ".log"
    )


def _failed(job_dir: Path) -> bool:
    """Whether ``metrics.csv`` is missing, unreadable or reports a failed run."""
    try:
        metrics = pd.read_csv(job_dir / METRICS)
    except (OSError, ValueError):
        return True
    if "status" not in metrics.columns:
        return False
    return bool(metrics["status"].astype(str).str.lower().isin(FAILED_STATUSES).any())


def write_job(job_dir: Path, num: int, overrides: Sequence[str]) -> None:
    """Record the job's number and overrides (at its start, so that even a killed job has it)."""
    record = {"num": int(num), "overrides": [str(o) for o in overrides]}
    write_text(json.dumps(record, indent=2) + "\n", Path(job_dir) / JOB)


def read_job(job_dir: Path) -> dict[str, Any] | None:
    """The job's ``{"num", "overrides"}``: from its record, else from Hydra's ``.hydra/``."""
    job_dir = Path(job_dir)
    try:
        record = json.loads((job_dir / JOB).read_text(encoding="utf-8"))
        return {"num": int(record["num"]), "overrides": [str(o) for o in record["overrides"]]}
    except (OSError, ValueError, KeyError, TypeError):
        pass
    try:
        overrides = yaml.safe_load((job_dir / ".hydra" / "overrides.yaml").read_text("utf-8"))
    except (OSError, yaml.YAMLError):
        return None
    try:
        hydra_cfg = yaml.safe_load((job_dir / ".hydra" / "hydra.yaml").read_text("utf-8"))
        num: int | None = int(hydra_cfg["hydra"]["job"]["num"])
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError):
        num = None
    return {"num": num, "overrides": [str(o) for o in overrides or []]}


def mark_complete(job_dir: Path, cfg: DictConfig) -> bool:
    """Write the job's marker if its outputs are those of a successful run; return whether."""
    job_dir = Path(job_dir)
    if _failed(job_dir):
        return False
    earlier = read_marker(job_dir)
    if earlier is not None and earlier["config_sha256"] != config_hash(cfg):
        return False  # another config's finished job, left alone (:func:`reuse`)
    marker = {
        "config_sha256": config_hash(cfg),
        "files": {p.name: file_hash(p) for p in output_files(job_dir)},
    }
    text = json.dumps(marker, indent=2, sort_keys=True) + "\n"
    path = job_dir / MARKER
    if not (path.is_file() and path.read_text(encoding="utf-8") == text):
        write_text(text, path)
    return True


def read_marker(job_dir: Path) -> dict[str, Any] | None:
    """The job's marker if it is readable and every file it lists has its recorded hash."""
    path = Path(job_dir) / MARKER
    try:
        marker = json.loads(path.read_text(encoding="utf-8"))
        files = marker["files"]
        if not isinstance(marker["config_sha256"], str) or METRICS not in files:
            return None
        for name, digest in files.items():
            if file_hash(Path(job_dir) / name) != digest:
                return None
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return marker


def is_complete(job_dir: Path, cfg_hash: str | None = None) -> bool:
    """Whether the job's outputs are complete (and, given ``cfg_hash``, of that config)."""
    marker = read_marker(job_dir)
    return marker is not None and (cfg_hash is None or marker["config_sha256"] == cfg_hash)


def reuse(cfg: DictConfig, job_dir: Path) -> float | None:
    """The hook at the start of a job: its earlier result if complete for ``cfg``, else None.

    Returns the IAE stored in the job's ``metrics.csv`` (the mean over its rows) and
    flags the job as reused. A finished job of another config is left as it is (one
    line on stderr, NaN) unless ``NLGPC_OVERWRITE=1``. Otherwise removes any stale
    marker, flag and error file, so that the job about to run is complete only once it
    has finished.
    """
    job_dir = Path(job_dir)
    marker = read_marker(job_dir)
    if marker is not None and marker["config_sha256"] != config_hash(cfg) and not overwrite():
        # a sweeper other than the basic one (whose sweeps are refused before the launch)
        print(
            f"error: hydra.sweep.dir: {job_dir} already holds a finished job of another "
            f"config, left as it is; set {OVERWRITE_ENV}=1 to replace it",
            file=sys.stderr,
        )
        return float("nan")
    if marker is not None and marker["config_sha256"] == config_hash(cfg):
        write_text("", job_dir / REUSED)
        metrics = pd.read_csv(job_dir / METRICS)
        return float(metrics["iae"].mean()) if "iae" in metrics.columns else float("nan")
    for stale in (MARKER, REUSED, ERROR):  # the job starts from a clean slate
        (job_dir / stale).unlink(missing_ok=True)
    return None


def resume(cfg: DictConfig) -> float | None:
    """The hook in ``app.run.main``: :func:`reuse` for a job of a multirun, else None."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if not HydraConfig.initialized():
        return None
    hc = HydraConfig.get()
    if hc.mode != RunMode.MULTIRUN:
        return None  # a single run never reuses: its directory is its own
    return reuse(cfg, Path(hc.runtime.output_dir))


def was_reused(job_dir: Path) -> bool:
    """Whether the job's complete outputs were reused by the last invocation."""
    return (Path(job_dir) / REUSED).is_file()
