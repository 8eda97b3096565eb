"""``python -m experiments.report``: write REPORT.md from results/ (:mod:`.build`)."""

from ..app.entry import command
from .build import main

command(main)
