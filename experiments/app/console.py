"""The console's log handler: a reader that closes the pipe (``| head``) is no logging error.

:class:`ConsoleHandler` (``configs/hydra/job_logging/nlgpc.yaml``) sends stdout to
``/dev/null`` once its reader has gone and records it (:data:`CLOSED`); the command then
ends with one line and status 2 (:func:`experiments.app.run.cli`). The labels of the two
IAEs live here too, so that lines, summaries and plots say the same words.
"""

from __future__ import annotations

import logging
import os
import sys

IAE_WHOLE = "IAE whole"
"""The label of ``metrics.csv``'s ``iae``: Σ |w − y| over the whole run, start-up included."""
IAE_POST = "IAE post-start-up"
"""The label of ``iae_post``: Σ |w − y| from the first setpoint change on
(:mod:`experiments.app.post`)."""
METRIC_LABELS = {"iae": IAE_WHOLE, "iae_post": IAE_POST}
"""What a user reads for a metrics column: one name per number, in every line and plot."""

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
