"""The console's log handler: a reader that closes the pipe (``| head``) is no logging error.

``configs/hydra/job_logging/nlgpc.yaml`` names :class:`ConsoleHandler` for the console.
When stdout's reader has gone, the handler sends stdout to ``/dev/null`` and records it
(:data:`CLOSED`) instead of printing logging's traceback; the command then ends with one
line and status 2 (:func:`experiments.app.run.cli`). Everything the run writes into its
directory, ``run.log`` included, is written all the same.
"""

from __future__ import annotations

import logging
import os
import sys

CLOSED: list[bool] = []  # non-empty once stdout's reader has closed the pipe


def stdout_to_devnull() -> None:
    """Point stdout's file descriptor at ``/dev/null`` (later writes and the last flush pass)."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)


class ConsoleHandler(logging.StreamHandler):  # type: ignore[type-arg]
    """A ``StreamHandler`` that turns a closed pipe into :data:`CLOSED`."""

    def handleError(self, record: logging.LogRecord) -> None:
        if isinstance(sys.exc_info()[1], BrokenPipeError):
            if not CLOSED:
                CLOSED.append(True)
                stdout_to_devnull()
            return
        super().handleError(record)
