"""Test session setup: the app is imported from this checkout, in subprocesses too.

The Hydra app ``experiments`` is not installed as a top-level package (setup.py
installs it as ``nlgpc_experiments``): it is found from the repository root, as
``pythonpath = ["."]`` in pyproject.toml does for this process. Tests that start
``python -m experiments.run`` from another folder get the root on PYTHONPATH.
"""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
_paths = [str(ROOT), *filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep))]
os.environ["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(_paths))
