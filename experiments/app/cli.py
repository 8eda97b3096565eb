"""Console entry point ``nlgpc-run``: the same app as ``python -m experiments.run``.

Installed (as ``nlgpc_experiments``, never a top-level ``experiments``) it reads the
shipped configs and writes below the working directory; in a checkout it reads the
checkout's ``configs/`` (:mod:`experiments.app.io`).
"""

from __future__ import annotations

from .run import cli


def main() -> None:
    """Run the app with the command line's arguments."""
    cli()


if __name__ == "__main__":
    from .entry import command

    command(main)
