"""Running the chunks of a sweep: in process, on local worker processes, or on a dask cluster.

Every executor runs the same chunks (the same poses, in the same order) with the same
function, :func:`run_chunk`, so the results do not depend on where they were computed: each
pose's numbers depend on that pose alone. Results are gathered in chunk order; ``progress``
(a callable ``progress(done_poses, total_poses)``) is called as chunks complete.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor, as_completed

import numpy as np

__all__ = ["run_chunk", "run_chunks", "run_chunks_shared", "output_layout"]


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


# ------------------------------------------------------------------ local processes, shared outputs

def output_layout(plan, N: int) -> dict:
    """name -> (shape, dtype) of the arrays a chunk solve returns for ``plan`` (N poses)."""
    nj = len(plan.joint_keys)
    lay = {"status": ((N,), np.int8), "coords": ((N, 6), np.float64)}
    if "displacement" in plan.outputs:
        lay["displacement"] = ((N, 6), np.float64)
    if "stiffness" in plan.outputs:
        lay["stiffness"] = ((N, 6, 6), np.float64)
    if "reactions" in plan.outputs:
        lay["reaction_base"] = ((N, nj, 6), np.float64)
        lay["reaction_joint"] = ((N, nj, 6), np.float64)
    if "frequencies" in plan.outputs:
        lay["frequencies"] = ((N, plan.n_modes), np.float64)
    return lay


def _shm_dir() -> str:
    import tempfile

    return "/dev/shm" if os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK) else tempfile.gettempdir()


_WORKER_PLAN = None


def _init_worker(plan):  # pragma: no cover - runs in worker processes
    """Worker set-up: one thread for BLAS, and the plan received once (its compiled robot,
    home pose and lane constants then cached across this worker's chunks)."""
    global _WORKER_PLAN
    _limit_threads()
    _WORKER_PLAN = plan


def _run_chunk_into(ind, method, files: dict, start: int):  # pragma: no cover - in workers
    """Solve one chunk in a worker and write its rows straight into the shared output files
    (no result arrays through the pipe); returns the messages only."""
    res = run_chunk(_WORKER_PLAN, ind, method)
    n = len(ind)
    for key, (path, shape, dtype) in files.items():
        mm = np.memmap(path, dtype=dtype, mode="r+", shape=shape)
        mm[start:start + n] = res[key]
        mm.flush()
        del mm
    return res.get("message", {})


def run_chunks_shared(plan, chunks: list, *, method: str = "batched", workers: int = 2,
                      progress=None) -> dict:
    """Every chunk on ``workers`` local processes, each writing its rows into output arrays
    shared through memory-mapped files (in /dev/shm when available): the results do not
    travel through the process pipes (pickling them cost more than solving them). Returns
    the merged outputs (the layout of :func:`output_layout`, plus ``message``)."""
    import tempfile

    N = int(sum(len(c) for c in chunks))
    lay = output_layout(plan, N)
    tmp = tempfile.mkdtemp(prefix="pkm_ked_sweep_", dir=_shm_dir())
    files = {}
    try:
        for key, (shape, dtype) in lay.items():
            path = os.path.join(tmp, key + ".bin")
            np.memmap(path, dtype=dtype, mode="w+", shape=shape).flush()
            files[key] = (path, shape, dtype)
        starts = np.concatenate([[0], np.cumsum([len(c) for c in chunks])])
        messages: dict = {}
        done = 0
        with ProcessPoolExecutor(max_workers=int(workers), initializer=_init_worker, initargs=(plan,)) as ex:
            futs = {ex.submit(_run_chunk_into, c, method, files, int(starts[k])): k
                    for k, c in enumerate(chunks)}
            for fut in as_completed(futs):
                k = futs[fut]
                msgs = fut.result()
                messages.update({int(starts[k] + i): m for i, m in msgs.items()})
                done += len(chunks[k])
                if progress is not None:
                    progress(done, N)
        out = {}
        for key, (path, shape, dtype) in files.items():
            out[key] = np.array(np.memmap(path, dtype=dtype, mode="r", shape=shape))
        out["message"] = messages
        return out
    finally:
        for path, _, _ in files.values():
            try:
                os.remove(path)
            except OSError:
                pass
        try:
            os.rmdir(tmp)
        except OSError:
            pass
