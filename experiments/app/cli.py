"""Console entry point ``nlgpc-run``: the same app as ``python -m experiments.run``.

The package is installed as ``nlgpc_experiments`` (see ``setup.py``), never as a
top-level ``experiments``, a name that other distributions also put into
site-packages. The app reads ``configs/`` and writes ``results/`` beside its own
folder, so it runs from a source checkout installed in editable mode (``make
venv``); this shim puts that checkout first on ``sys.path`` and runs
``experiments.run`` as ``__main__``, exactly as ``python -m`` would (and puts it
on ``PYTHONPATH`` for the launchers' worker processes).
"""

from __future__ import annotations

import os
import runpy
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    """Run ``experiments.run`` with the command line's arguments."""
    if not (ROOT / "configs" / "config.yaml").is_file():
        sys.exit(
            f"error: nlgpc-run needs a source checkout (no configs/ beside {ROOT}); "
            "install one with `pip install -e .` or `make venv`"
        )
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    # launchers' worker processes (joblib, submitit) import `experiments` by name too
    paths = [str(ROOT), *filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep))]
    os.environ["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(paths))
    runpy.run_module("experiments.app.run", run_name="__main__", alter_sys=True)


if __name__ == "__main__":
    from .entry import command

    command(main)
