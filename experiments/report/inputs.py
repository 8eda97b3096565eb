"""The files of ``results/`` the report reads, each validated on read.

:data:`INPUTS` names every CSV a section reads and the columns it needs. A section reads
its file with :func:`read_input`: absent gives None (the section is left out, as when a
study has not been run), a file that is there but empty, garbage, truncated or lacking a
column it asks for raises :class:`~experiments.app.csvfile.BadFile`. :func:`check_inputs`
is what the command runs before it writes REPORT.md: every input of :data:`INPUTS` must be there
(:data:`OPTIONAL` aside) and valid, ``metrics.csv`` must hold every registered run and
``claims.csv`` every row of the claims table, and each run's trajectory, bands and config
must read, each trajectory as long as its run and the claims' counts must agree with
their rows (:mod:`experiments.app.rules`); otherwise REPORT.md is not written.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd
from omegaconf import DictConfig, OmegaConf

from ..app.csvfile import BadFile, first_line, missing_rows, read_csv
from ..app.io import PACKAGE
from ..app.rules import check_claims, check_trajectory_length
from ..claims.table import CLAIM_IDS, ROWS
from ..paper.registry import EXPERIMENTS
from ..paper.stored import metrics_frame

INPUTS: dict[str, tuple[str, ...]] = {
    "metrics.csv": ("name", "controller", "plant", "iae", "max_abs_offset", "status", "reason"),
    "claims.csv": (
        "claim",
        "kind",
        "statement",
        "n",
        "n_pass",
        "median",
        "threshold",
        "threshold_value",
        "rule",
        "counted",
        "verdict",
        "reason",
    ),
    "run_statuses.csv": ("run", "status", "seeds", "which"),
    "constraints.csv": ("study", "case", "seed"),
    "gpc_tuning_map.csv": (
        "model",
        "N2",
        "Nu",
        "T",
        "orders",
        "forgetting",
        "lam",
        "unstable_frac",
        "median_iae_post",
        "median_offset_post",
    ),
    "gpc_tuning_frontier.csv": (
        "model",
        "max_unstable_frac",
        "N2",
        "Nu",
        "T",
        "orders",
        "forgetting",
        "lam",
        "unstable_frac",
        "median_iae_post",
    ),
    "gpc_best_vs_nlgpc.csv": (
        "model",
        "median_iae_ratio_nlgpc_gpc",
        "nlgpc_median_iae_post",
        "nlgpc_unstable_frac",
    ),
    "yardsticks.csv": (
        "model",
        "noise",
        "noise_var",
        "controller",
        "seeds",
        "unstable_frac",
        "median_iae_post",
        "ratio_to_nmpc_local",
        "ratio_to_nlgpc_fixed",
    ),
    "yardsticks_limit.csv": ("model", "controller", "start", "stage", "best", "iae", "status"),
    "disturbances.csv": ("scenario", "model", "controller", "seeds"),
    "causes.csv": ("cause", "explains", "statement", "verdict", "citation"),
    "multiverse.csv": (
        "ledger",
        "option",
        "claim",
        "verdict",
        "n",
        "n_pass",
        "median",
        "default",
        "seeds",
    ),
    "gpc_order_selection.csv": ("plant", "nA", "nB", "score", "selected"),
    "sweeps/nlgpc_lambda_bias.csv": ("lam", "offset_post", "predicted_bias"),
    "sweeps/gpc_lambda.csv": (),
    "timing.csv": (),
    "claims_per_seed.csv": ("claim", "run", "value", "stable"),
    "ledger.csv": ("id", "value", "support", "primary"),
    "claims_by_level.csv": ("claim", "level", "n", "n_pass"),
}
"""Every CSV of ``results/`` a section reads (relative path) → the columns it needs."""
OPTIONAL = ("timing.csv", "claims_per_seed.csv", "ledger.csv", "claims_by_level.csv")
"""The inputs a complete report may lack (their section is left out)."""
TRAJECTORY_COLUMNS = ("t", "y", "u")
BAND_COLUMNS = ("t", "n_running", "y_q10", "y_q90")


PRODUCERS = {
    "multiverse.csv": "studies.multiverse",
    "ledger.csv": "studies.ledger_csv",
    "gpc_tuning_map.csv": "studies.tuning_map",
    "gpc_tuning_frontier.csv": "studies.tuning_map",
    "gpc_best_vs_nlgpc.csv": "studies.tuning_map",
    "yardsticks.csv": "studies.yardsticks",
    "yardsticks_limit.csv": "studies.yardsticks",
    "disturbances.csv": "studies.disturbances",
    "causes.csv": "studies.causes",
}
"""The module (below the package) that writes each input; the others are the paper's
(``paper.reproduce``)."""


def report_command() -> str:
    """How the user runs the report: the installed command, or the checkout's module."""
    return "nlgpc-report" if PACKAGE.name != "experiments" else "python -m experiments.report"


def what_writes(rel: str) -> str:
    """The command (as the user types it, installed or not) that writes input ``rel``."""
    return f"python -m {PACKAGE.name}.{PRODUCERS.get(rel, 'paper.reproduce --no-figures')}"


def _present(rd: Path, rel: str) -> None:
    """:class:`BadFile` naming the command that writes ``rel`` if it is not in ``rd``."""
    if (rd / rel).exists():
        return
    if not (rd / "metrics.csv").exists():  # an empty folder: no results at all
        raise BadFile(
            rd / "metrics.csv",
            f"missing: no results here; build them with `{what_writes('metrics.csv')}` "
            f"(the paper's runs and claims) and the studies, or give the report a results "
            f"folder: `{report_command()} --results DIR`",
        )
    raise BadFile(rd / rel, f"missing; `{what_writes(rel)}` writes it")


def read_input(path: Path, columns: Sequence[str] = ()) -> pd.DataFrame | None:
    """The input CSV at ``path``, validated (whole, and with ``columns``); None if absent.

    The columns every section needs are checked by :func:`check_inputs` (the command);
    a section called alone, on a folder of its own files, needs only its own.
    """
    path = Path(path)
    if not path.exists():
        return None
    return read_csv(path, columns)


def read_metrics_input(results_dir: Path) -> pd.DataFrame:
    """``metrics.csv`` validated, indexed by run name (``metrics_frame``)."""
    path = Path(results_dir) / "metrics.csv"
    return metrics_frame(read_csv(path, INPUTS["metrics.csv"], dtype={"reason": str}))


def read_bands_input(name: str, results_dir: Path) -> pd.DataFrame | None:
    """The run's ``bands/<name>.csv`` validated; None if absent."""
    path = Path(results_dir) / "bands" / f"{name}.csv"
    return read_csv(path, BAND_COLUMNS) if path.exists() else None


def check_trajectory(name: str, results_dir: Path, metrics: pd.DataFrame | None = None) -> None:
    """:class:`BadFile` unless the run's ``trajectories/<name>.csv`` reads and, given the
    results' ``metrics`` (indexed by name), is as long as the run (its stored config)."""
    rd = Path(results_dir)
    path = rd / "trajectories" / f"{name}.csv"
    traj = read_csv(path, TRAJECTORY_COLUMNS, rows=False)
    if metrics is not None:
        config = rd / "configs" / f"{name}.yaml"
        samples = _check_config(config).get("samples")
        check_trajectory_length(path, len(traj), samples, config, metrics.loc[name])


def check_inputs(results_dir: Path) -> None:
    """:class:`BadFile` for the first input that is missing, invalid or incomplete."""
    rd = Path(results_dir)
    for rel, columns in INPUTS.items():
        if rel in OPTIONAL and not (rd / rel).exists():
            continue
        _present(rd, rel)
        read_csv(rd / rel, columns)
    for f in sorted((rd / "sweeps").glob("*.csv")):
        read_csv(f)
    metrics = read_metrics_input(rd)
    missing_rows(rd / "metrics.csv", metrics.index, EXPERIMENTS, "name")
    claims = read_csv(rd / "claims.csv", INPUTS["claims.csv"])
    missing_rows(rd / "claims.csv", claims["claim"], [*CLAIM_IDS, *(r.id for r in ROWS)], "claim")
    check_claims(rd / "claims.csv", rd / "claims_per_seed.csv")
    for name in metrics.index.intersection(list(EXPERIMENTS)):
        check_trajectory(name, rd, metrics)  # and its config
        read_bands_input(name, rd)


def _check_config(path: Path) -> DictConfig:
    """``path``, a run's stored config; :class:`BadFile` unless it is a YAML mapping."""
    if not path.is_file():
        raise BadFile(path, "missing")
    try:
        cfg = OmegaConf.load(path)
    except Exception as e:  # any parse error is the file's: one line
        raise BadFile(path, f"not a YAML config: {first_line(e)}") from None
    if not OmegaConf.is_dict(cfg) or "plant" not in cfg or "controller" not in cfg:
        raise BadFile(path, "not a run's config (no plant or controller)")
    return cfg
