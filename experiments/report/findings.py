"""Section on NLGPC's weight on x: ``sweeps/nlgpc_lambda_bias.csv``, measured against predicted."""

from __future__ import annotations

from pathlib import Path

from .format import fmt, markdown_table
from .inputs import read_input


def findings_section(results_dir: Path) -> str:
    """NLGPC's steady-state error against λ, measured and predicted (sweeps/nlgpc_lambda_bias)."""
    df = read_input(Path(results_dir) / "sweeps" / "nlgpc_lambda_bias.csv")
    if df is None:
        return ""
    cols = [c for c in ("lam", "offset_post", "predicted_bias", "iae") if c in df.columns]
    rel = (df["offset_post"] - df["predicted_bias"]).abs() / df["predicted_bias"].abs()
    return "\n".join(
        [
            "## NLGPC's weight on x: measured and predicted steady-state error",
            "",
            f"Model 1 with its true parameters (fixed estimator), no noise, λ from "
            f"{fmt(df['lam'].min())} to {fmt(df['lam'].max())} "
            "(`sweeps/nlgpc_lambda_bias.csv`; predicted = w·κ/(1 + κ), "
            "`nlgpc.noise.lambda_bias`): the measured offset differs from the prediction by "
            f"at most {fmt(100 * float(rel.max()))} % of it.",
            "",
            markdown_table(df, cols),
            "",
        ]
    )
