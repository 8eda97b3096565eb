"""Package layout only; the metadata is in pyproject.toml.

The Hydra app in ``experiments/`` is installed under the import name
``nlgpc_experiments``: a top-level ``experiments`` package is a generic name that
other distributions also install into site-packages, and two of them overwrite
each other's files. From the repository root ``python -m experiments.run`` keeps
working (the current directory comes first on ``sys.path``).

The wheel holds every subpackage of ``experiments/`` (as ``nlgpc_experiments.*``),
``configs/`` as package data in ``nlgpc_experiments/configs/`` (where
``experiments.app.io`` finds it when installed), the figure style file, the report's
templates, and the Hydra sweeper plugin ``hydra_plugins.nlgpc_resume`` (plugins must live
in the ``hydra_plugins`` namespace package for Hydra to find them). The examples of a user's
own plant (``experiments/examples``) ship too, with their config folder as package
data (``hydra.searchpath=[pkg://nlgpc_experiments.examples.configs]``).
"""

from setuptools import find_namespace_packages, find_packages, setup

APP = "nlgpc_experiments"
app_packages = [
    APP + name.removeprefix("experiments")
    for name in find_packages(include=["experiments", "experiments.*"])
]

setup(
    packages=[
        *find_packages(include=["nlgpc", "nlgpc.*"]),
        *app_packages,
        f"{APP}.configs",
        f"{APP}.examples.configs",
        *find_namespace_packages(include=["hydra_plugins.*"]),
    ],
    package_dir={APP: "experiments", f"{APP}.configs": "configs"},
    package_data={
        f"{APP}.paper": ["*.mplstyle"],
        f"{APP}.report": ["templates/*.j2"],  # REPORT.md's section templates
        f"{APP}.configs": ["*.yaml", "**/*.yaml"],
        f"{APP}.examples.configs": ["**/*.yaml"],  # a user's config folder, the example's
    },
)
