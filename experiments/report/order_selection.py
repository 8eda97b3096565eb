"""Section "GPC order selection": ``results/gpc_order_selection.csv``
(``templates/order_selection.md.j2``)."""

from __future__ import annotations

from pathlib import Path

from ..app.compose import compose_config
from ..paper.ledger import config_value
from .format import fmt, render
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
    if df is None:
        return render("order_selection.md.j2", df=None)
    sel = df[df["selected"].astype(str).str.lower() == "true"].copy()
    own = {p: _plant_linear_orders(p) for p in sel["plant"].unique()}
    sel["plant's own linear (nA, nB)"] = [
        config_value(list(own[p])) if own[p] else "" for p in sel["plant"]
    ]
    sel["same"] = [
        own[p] is not None and (int(a), int(b)) == own[p]
        for p, a, b in zip(sel["plant"], sel["nA"], sel["nB"], strict=True)
    ]
    spreads = [
        f"{p} {fmt(100 * (g['score'].max() - g['score'].min()) / g['score'].min())} %"
        for p, g in df[df["nA"] >= 2].groupby("plant", sort=True)
    ]
    return render(
        "order_selection.md.j2", df=df, selected=sel.drop(columns=["selected"]), spreads=spreads
    )
