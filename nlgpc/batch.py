"""The batched engine's old home, kept as an alias: the closed loop is :mod:`nlgpc.loop`.

Every run is a batch (a single run is a batch of one), so :func:`run_batch` and
:class:`BatchResult` live in :mod:`nlgpc.loop` and are exported by :mod:`nlgpc`.
"""

from nlgpc.loop import BatchResult, run_batch

__all__ = ["BatchResult", "run_batch"]
