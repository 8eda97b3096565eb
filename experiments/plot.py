"""``python -m experiments.plot RUN_DIR``: a plot of a run or a sweep (experiments.app.plot)."""

from .app.entry import command
from .app.plot import main

if __name__ == "__main__":
    command(main)
