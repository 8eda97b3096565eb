"""``python -m experiments.run``: the one-experiment app (:mod:`experiments.run`)."""

from .app.run import cli

if __name__ == "__main__":
    cli()
