"""Section "Ambiguity ledger": :data:`experiments.paper.ledger.LEDGER` as a table."""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

from ..paper.ledger import LEDGER, Ambiguity
from .format import config_value, markdown_table


def ledger_table(ledger: Sequence[Ambiguity] = LEDGER) -> str:
    """The ambiguity ledger as one markdown table."""
    rows = []
    for a in ledger:
        keys = "<br>".join(
            f"`{s.key}` = `{config_value(s.default)}`"
            + (f" ({', '.join(s.overrides)})" if s.overrides else "")
            for s in a.settings
        )
        rows.append(
            {
                "id": a.id,
                "topic": a.topic,
                "the paper": a.paper,
                "switch = default": keys,
                "default": a.default,
                "options": a.options,
                "why": a.why,
            }
        )
    return markdown_table(pd.DataFrame(rows))


def ledger_section() -> str:
    return "\n".join(
        [
            "## Ambiguity ledger (method §12)",
            "",
            "Every place where the paper is silent or contradicts itself is a config switch. "
            "The key and its default below are checked against the composed config by "
            "`tests/test_report.py`; set any of them on the command line, e.g. "
            "`python -m experiments.run experiment=fig3 estimator.dead_zone=0`.",
            "",
            ledger_table(),
            "",
        ]
    )
