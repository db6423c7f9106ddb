"""Running the chunks of a sweep: in process, on local worker processes, or on a dask cluster.

Every executor runs the same chunks (the same poses, in the same order) with the same
function, :func:`run_chunk`, so the results do not depend on where they were computed: each
pose's numbers depend on that pose alone. Results are gathered in chunk order; ``progress``
(a callable ``progress(done_poses, total_poses)``) is called as chunks complete.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor, as_completed

import numpy as np

__all__ = ["run_chunk", "run_chunks"]


def run_chunk(plan, ind: np.ndarray, method: str = "batched") -> dict:
    """One chunk: ``method`` ``"batched"`` (:func:`.core.solve_chunk`) or ``"loop"``
    (:func:`.loop.solve_chunk_loop`)."""
    if method == "loop":
        from .loop import solve_chunk_loop

        return solve_chunk_loop(plan, ind)
    from .core import solve_chunk

    return solve_chunk(plan, ind)


def _limit_threads():  # pragma: no cover - runs in worker processes
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except Exception:
        pass


def run_chunks(plan, chunks: list, *, method: str = "batched", workers: int | None = None,
               scheduler=None, progress=None, sink=None) -> list:
    """Results of every chunk (a list of (N_k, n_ind) arrays), in order. With ``sink``
    (``sink(k, result)``) each result is handed over as it arrives and not kept (the list
    returned holds None): the memory of a long sweep stays that of its output."""
    total = int(sum(len(c) for c in chunks))
    done = 0
    results: list = [None] * len(chunks)

    def tick(k):
        nonlocal done
        if sink is not None:
            sink(k, results[k])
            results[k] = None
        done += len(chunks[k])
        if progress is not None:
            progress(done, total)

    if scheduler is not None:
        return _run_dask(plan, chunks, method, scheduler, tick, results)
    if workers is not None and int(workers) > 1 and len(chunks) > 1:
        with ProcessPoolExecutor(max_workers=int(workers), initializer=_limit_threads) as ex:
            futs = {ex.submit(run_chunk, plan, c, method): k for k, c in enumerate(chunks)}
            for fut in as_completed(futs):
                k = futs[fut]
                results[k] = fut.result()
                tick(k)
        return results
    for k, c in enumerate(chunks):
        results[k] = run_chunk(plan, c, method)
        tick(k)
    return results


def _run_dask(plan, chunks, method, scheduler, tick, results) -> list:
    """``scheduler``: a ``dask.distributed.Client``, or an address ``"tcp://host:port"``."""
    try:
        from dask.distributed import Client, as_completed as dask_completed
    except ImportError as err:  # pragma: no cover - the optional extra
        from ...errors import SolverError

        raise SolverError("a dask scheduler was given but dask.distributed is not installed "
                          "(pip install 'pkm-ked[dask]')") from err
    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else scheduler
    try:
        plan_f = client.scatter(plan, broadcast=True)
        futs = client.map(run_chunk, [plan_f] * len(chunks), chunks, [method] * len(chunks),
                          pure=False)
        index = {f.key: k for k, f in enumerate(futs)}
        for fut in dask_completed(futs):
            k = index[fut.key]
            results[k] = fut.result()
            tick(k)
        return results
    finally:
        if own:
            client.close()
