"""The batched engine: S closed loops of one structure advanced in one vectorised pass.

Every array of the batch has the members on its *last* axis (time, when there is
one, on axis 0): a signal buffer is ``(samples, S)``, θ̂ is ``(n_params, S)``,
the UD factor ``(n, n, S)``. Each member is the single run of
:func:`nlgpc.loop.run_closed_loop` with its own random stream, to round-off
(tested over every paper experiment). A member that leaves the envelope or hits
numerical trouble is frozen and flagged; the others go on.

    res = run_batch(plant, controller, w, rngs=[np.random.default_rng(s) for s in seeds],
                    bounds=(-100, 100), estimator=est)
    res.member(3)  # the Result of the fourth member
"""

from nlgpc.batch.loop import BatchResult, run_batch, supports

__all__ = ["BatchResult", "run_batch", "supports"]
