"""Run one closed-loop experiment composed from ``configs/``.

    python -m experiments.run plant=model2 controller=gpc controller.lam=0.1 seed=3
    python -m experiments.run experiment=fig8
    python -m experiments.run -m controller.lam=1e-4,1e-2,1 seed=0,1,2

Writes ``trajectory.csv``, ``metrics.csv`` and ``config.yaml`` into the Hydra
output directory (``hydra.run.dir=DIR`` places it). A value out of range exits
with status 2 and one line naming the key, before anything is simulated; an
unknown key or a wrong type is reported by Hydra itself (status 1).
"""

from __future__ import annotations

import sys
from pathlib import Path

import hydra
import pandas as pd
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from experiments.build import ConfigError, run_config
from experiments.io import write_csv, write_text
from experiments.schemas import register
from experiments.sweep import resume

register()


def run(cfg: DictConfig, out_dir: Path) -> dict:
    """Run ``cfg`` and write its three files into ``out_dir``; return the metrics row."""
    result, row = run_config(cfg)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_csv(result.to_frame(), out_dir / "trajectory.csv")
    write_csv(pd.DataFrame([row]), out_dir / "metrics.csv")
    write_text(OmegaConf.to_yaml(cfg, resolve=True), out_dir / "config.yaml")
    return row


@hydra.main(version_base="1.3", config_path="../configs", config_name="config")
def main(cfg: DictConfig) -> float:
    """Hydra entry point; returns the IAE so that sweepers can minimise it."""
    if (reused := resume(cfg)) is not None:
        return reused  # a sweep run again: this job's outputs are complete for this config
    try:
        row = run(cfg, Path(HydraConfig.get().runtime.output_dir))
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
    status = (
        f"UNSTABLE at t={row['unstable_at']:.0f} ({row['reason']})" if row["unstable"] else "ok"
    )
    print(
        f"{row['name']}: {row['plant']} / {row['controller']} / seed {row['seed']}: "
        f"IAE {row['iae']:.4g}, max |offset| {row['max_abs_offset']:.3g}, {status}"
    )
    return float(row["iae"])


if __name__ == "__main__":
    main()
