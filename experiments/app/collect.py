"""One table per sweep: ``summary.csv`` at the sweep's root, one row per job (per seed).

    python -m experiments.app.collect DIR [--out PATH]

The table the sweep callback writes when a multirun ends, for a sweep interrupted or run
elsewhere. Columns: the job's overrides as typed (``controller.lam``, ``seed`` …), every
column of its ``metrics.csv`` (one row per row there; a column named like an override is
dropped where equal, else kept as ``metrics.<name>``), then ``status``, ``reused``,
``job_dir``. ``status`` is ``metrics.csv``'s (``complete`` if it has none),
``incomplete`` for outputs not complete (unfinished, or another config's), ``failed`` for
a refused job (its reason in ``error``), ``not started`` for a job of ``.sweep.json``
without a folder.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from .io import write_csv
from .sweep import (
    ERROR,
    FAILED_STATUSES,
    JOB,
    METRICS,
    SWEEP_JOBS,
    is_complete,
    read_job,
    was_reused,
)

SUMMARY = "summary.csv"
TAIL = ("status", "reused", "job_dir")
NOT_STARTED = "not started"


def job_dirs(sweep_dir: Path) -> list[Path]:
    """The job directories under ``sweep_dir``, in job order.

    A job directory holds the record the sweep callback writes when the job starts
    (``.job.json``) or, in a sweep run without it, Hydra's ``.hydra/overrides.yaml``.
    """
    sweep_dir = Path(sweep_dir)
    found = {
        p.parent.parent if p.name == "overrides.yaml" else p.parent
        for pattern in (JOB, ".hydra/overrides.yaml")
        for p in sweep_dir.rglob(pattern)
        if ".submitit" not in p.relative_to(sweep_dir).parts
    }
    return sorted(found, key=lambda d: (_job_num(d), _natural(d.relative_to(sweep_dir))))


def _job_num(job_dir: Path) -> float:
    job = read_job(job_dir)
    return float("inf") if job is None or job["num"] is None else float(job["num"])


def _natural(path: Path) -> list[Any]:
    return [(0, int(t), "") if t.isdigit() else (1, 0, t) for t in re.split(r"(\d+)", str(path))]


def parse_overrides(overrides: Sequence[str]) -> dict[str, Any]:
    """Overrides as columns: ``["controller.lam=0.01"]`` → ``{"controller.lam": 0.01}``.

    Keys are the override's key or group as typed (without ``+``/``++``/``~``);
    a scalar value keeps its type, anything else (a list, a dict) its text.
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser

    out: dict[str, Any] = {}
    for ov in OverridesParser.create().parse_overrides(list(overrides)):
        key = ov.key_or_group + (f"@{ov.package}" if ov.package else "")
        if ov.is_delete():
            out[key] = "~"
            continue
        value = ov.value()
        scalar = value is None or isinstance(value, bool | int | float | str)
        out[key] = value if scalar else ov.get_value_element_as_str()
    return out


def job_rows(job_dir: Path, sweep_dir: Path) -> list[dict[str, Any]]:
    """The summary rows of one job: its overrides, its metrics rows, status, reused, dir."""
    job = read_job(job_dir)
    overrides = parse_overrides(job["overrides"] if job else [])
    complete = is_complete(job_dir)
    metrics = None
    with contextlib.suppress(OSError, ValueError):
        metrics = pd.read_csv(job_dir / METRICS)
    failed = (
        metrics is not None
        and "status" in metrics.columns
        and metrics["status"].astype(str).str.lower().isin(FAILED_STATUSES).any()
    )
    tail = {"reused": complete and was_reused(job_dir), "job_dir": _rel(job_dir, sweep_dir)}
    if not complete and (job_dir / ERROR).is_file():  # refused: its one-line reason
        error = (job_dir / ERROR).read_text(encoding="utf-8").strip()
        return [{**overrides, "error": error, "status": "failed", **tail}]
    if metrics is None or metrics.empty or not (complete or failed):
        return [{**overrides, "status": "incomplete", **tail}]
    rows = []
    for rec in metrics.to_dict(orient="records"):
        status = rec.pop("status", "complete")
        rows.append({**overrides, **_tag(rec, overrides), "status": status, **tail})
    return rows


def _rel(job_dir: Path, sweep_dir: Path) -> str:
    return job_dir.relative_to(sweep_dir).as_posix()


def _tag(rec: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """Metrics with the names of overrides renamed ``metrics.<name>`` (dropped later if equal)."""
    return {(f"metrics.{k}" if k in overrides or k in TAIL else k): v for k, v in rec.items()}


def _same(a: Any, b: Any) -> bool:
    if pd.isna(a) and pd.isna(b):
        return True
    try:
        return float(a) == float(b)
    except (TypeError, ValueError):
        return str(a) == str(b)


def planned_jobs(sweep_dir: Path) -> list[dict[str, Any]]:
    """The sweep's job list, ``[{"num", "overrides"}]`` (empty without ``.sweep.json``)."""
    try:
        record = json.loads((Path(sweep_dir) / SWEEP_JOBS).read_text(encoding="utf-8"))
        return [
            {"num": int(r["num"]), "overrides": [str(o) for o in r["overrides"]]} for r in record
        ]
    except (OSError, ValueError, KeyError, TypeError):
        return []


def not_started(sweep_dir: Path, jobs: Sequence[Path]) -> list[tuple[int, list[str]]]:
    """``(num, overrides)`` of the planned jobs that no job directory records."""
    seen = set()
    for job in jobs:
        record = read_job(job)
        if record is not None:
            seen.add(tuple(record["overrides"]))
    planned = planned_jobs(sweep_dir)
    return [(r["num"], r["overrides"]) for r in planned if tuple(r["overrides"]) not in seen]


def summarize(sweep_dir: Path) -> pd.DataFrame:
    """The summary table of the sweep at ``sweep_dir`` (empty when it holds no job)."""
    sweep_dir = Path(sweep_dir)
    jobs = job_dirs(sweep_dir)
    keyed = [(_job_num(job), i, job_rows(job, sweep_dir)) for i, job in enumerate(jobs)]
    missing = not_started(sweep_dir, jobs)
    for num, overrides in missing:
        tail = {"status": NOT_STARTED, "reused": False, "job_dir": ""}
        keyed.append((float(num), len(keyed), [{**parse_overrides(overrides), **tail}]))
    rows = [row for _, _, job_rows_ in sorted(keyed, key=lambda k: k[:2]) for row in job_rows_]
    records = [read_job(job) for job in jobs]
    typed = [r["overrides"] if r else [] for r in records] + [o for _, o in missing]
    override_cols = list(dict.fromkeys(k for ov in typed for k in parse_overrides(ov)))
    metric_cols = list(
        dict.fromkeys(k for row in rows for k in row if k not in override_cols and k not in TAIL)
    )
    df = pd.DataFrame(rows, columns=[*override_cols, *metric_cols, *TAIL])
    for col in [c for c in metric_cols if c.startswith("metrics.")]:
        name = col.removeprefix("metrics.")
        if name in df.columns and all(
            _same(a, b) for a, b in zip(df[name], df[col], strict=True) if not pd.isna(b)
        ):
            df = df.drop(columns=col)
    df["reused"] = df["reused"].astype(bool)
    return df


def write_summary(sweep_dir: Path, out: Path | None = None) -> tuple[Path, pd.DataFrame]:
    """Write the summary of ``sweep_dir`` (to ``out``, default ``sweep_dir/summary.csv``)."""
    df = summarize(sweep_dir)
    path = Path(out) if out is not None else Path(sweep_dir) / SUMMARY
    write_csv(df, path)
    return path, df


def describe(df: pd.DataFrame) -> str:
    """One line: rows, jobs, how many reused and how many incomplete."""
    started = df[df["status"] != NOT_STARTED].drop_duplicates("job_dir")
    n_reused = int(started["reused"].sum())
    n_incomplete = int((started["status"] == "incomplete").sum())
    n_missing = int((df["status"] == NOT_STARTED).sum())
    missing = f", {n_missing} not started" if n_missing else ""
    return (
        f"{len(df)} rows from {len(started) + n_missing} jobs ({n_reused} reused, "
        f"{n_incomplete} incomplete{missing})"
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep_dir", type=Path, help="the sweep's root (its hydra.sweep.dir)")
    parser.add_argument("--out", type=Path, default=None, help="default: DIR/summary.csv")
    args = parser.parse_args(argv)
    if not args.sweep_dir.is_dir():
        print(f"error: sweep_dir: no directory {args.sweep_dir}", file=sys.stderr)
        return 2
    if not job_dirs(args.sweep_dir) and not planned_jobs(args.sweep_dir):
        print(f"error: sweep_dir: no job directory under {args.sweep_dir}", file=sys.stderr)
        return 2
    path, df = write_summary(args.sweep_dir, args.out)
    print(f"summary: {describe(df)} -> {path}")
    return 0


if __name__ == "__main__":
    from .entry import command

    command(main)
