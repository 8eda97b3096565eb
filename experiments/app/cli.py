"""Console entry point ``nlgpc-run``: the same app as ``python -m experiments.run``.

The package is installed as ``nlgpc_experiments`` (see ``setup.py``), never as a
top-level ``experiments``, a name that other distributions also put into
site-packages. Installed from a wheel it reads the configs shipped in the package and
writes its outputs below the current working directory (``outputs/``, ``multirun/``);
in a checkout (``make venv``, an editable install) it reads the checkout's
``configs/`` (:mod:`experiments.app.io`).
"""

from __future__ import annotations

from .run import cli


def main() -> None:
    """Run the app with the command line's arguments."""
    cli()


if __name__ == "__main__":
    from .entry import command

    command(main)
