"""Package layout only; the metadata is in pyproject.toml.

The Hydra app in ``experiments/`` is installed under the import name
``nlgpc_experiments``: a top-level ``experiments`` package is a generic name that
other distributions also install into site-packages, and two of them overwrite
each other's files. From the repository root ``python -m experiments.run`` keeps
working (the current directory comes first on ``sys.path``).
"""

from setuptools import find_packages, setup

setup(
    packages=[*find_packages(include=["nlgpc", "nlgpc.*"]), "nlgpc_experiments"],
    package_dir={"nlgpc_experiments": "experiments"},
)
