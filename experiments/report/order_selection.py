"""Section "GPC order selection": ``results/gpc_order_selection.csv``."""

from __future__ import annotations

from pathlib import Path

from ..app.compose import compose_config
from ..paper.ledger import config_value
from .format import fmt, markdown_table
from .inputs import read_input


def _plant_linear_orders(plant: str) -> tuple[int, int] | None:
    """The plant's own linear orders (nA, degree of B_1), or None for the CSTR."""
    p = compose_config([f"plant={plant}"]).plant
    if p.kind != "hammerstein":
        return None
    return len(p.A) - 1, len(p.B[0]) - 1


def order_selection_section(results_dir: Path) -> str:
    """Method §8 / A15: the selected GPC orders per plant and the whole table."""
    df = read_input(Path(results_dir) / "gpc_order_selection.csv")
    parts = ["## GPC order selection (method §8, A15)", ""]
    if df is None:
        return "\n".join([*parts, "Not run (`results/gpc_order_selection.csv` missing).", ""])
    sel = df[df["selected"].astype(str).str.lower() == "true"].copy()
    own = {p: _plant_linear_orders(p) for p in sel["plant"].unique()}
    sel["plant's own linear (nA, nB)"] = [
        config_value(list(own[p])) if own[p] else "" for p in sel["plant"]
    ]
    sel["same"] = [
        own[p] is not None and (int(a), int(b)) == own[p]
        for p, a, b in zip(sel["plant"], sel["nA"], sel["nB"], strict=True)
    ]
    parts += [
        "Linear ARX models A y = B u(t−1) of every candidate order were fitted to "
        "identification data from each plant over its operating range; the score is the "
        "free-run error on validation data, and the fewest parameters close to the best "
        "score are kept (method §8). The GPC runs use these selected orders (A15: "
        "`controller.orders=selected`, the default, with the identification data seeded by "
        "`controller.order_seed`); `controller.orders=plant` gives GPC the plant's own linear "
        "orders instead. Spread of the scores of the candidates with nA ≥ 2, relative to the "
        "best of them: "
        + "; ".join(
            f"{p} {fmt(100 * (g['score'].max() - g['score'].min()) / g['score'].min())} %"
            for p, g in df[df["nA"] >= 2].groupby("plant", sort=True)
        )
        + ".",
        "",
        "Selected orders:",
        "",
        markdown_table(sel.drop(columns=["selected"])),
        "",
        "<details><summary>All candidates</summary>",
        "",
        markdown_table(df),
        "",
        "</details>",
        "",
    ]
    return "\n".join(parts)
