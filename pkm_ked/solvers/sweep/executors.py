"""Running the chunks of a sweep: in process, on local worker processes, or on a dask cluster.

Every executor runs the same chunks (the same poses, in the same order) with the same
function, :func:`run_chunk`, so the results do not depend on where they were computed: each
pose's numbers depend on that pose alone. Results are gathered in chunk order; ``progress``
(a callable ``progress(done_poses, total_poses)``) is called as chunks complete.

Interruptions: an exception in the parent (KeyboardInterrupt on SIGINT, the CLI's
``Terminated`` on SIGTERM, any error) terminates the worker processes at once, without
waiting for their chunks, and removes the shared output files. Workers ignore SIGINT (the
parent decides) and end themselves, removing the shared files, when the parent dies without
cleaning up (SIGKILL, a crash): nothing is left waiting or in ``/dev/shm``.
"""

from __future__ import annotations

import os
import shutil
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

import numpy as np

__all__ = ["run_chunk", "run_chunks", "run_chunks_shared", "output_layout", "connect_scheduler",
           "available_cores", "DEFAULT_SCHEDULER_TIMEOUT"]

#: seconds to wait for a dask scheduler to answer before giving up
DEFAULT_SCHEDULER_TIMEOUT = 20.0

#: prefix of the shared-memory directories of a sweep; the owner's pid follows
_SHM_PREFIX = "pkm_ked_sweep_"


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


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity, else the machine's count)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _clamp_workers(workers) -> int:
    """``workers`` as an int in 1 .. the available cores (a larger number only oversubscribes:
    the CLI warns when it clamps)."""
    from ...errors import ModelError

    try:
        n = int(workers)
    except (TypeError, ValueError):
        raise ModelError(f"workers must be an integer, got {workers!r}", path="workers",
                         expected="a positive integer", got=repr(workers)) from None
    if n < 1:
        raise ModelError("workers must be at least 1", path="workers", expected="a positive integer", got=str(n))
    return min(n, available_cores())


#: in a worker: the pid of the process that started its pool (None elsewhere)
_PARENT: int | None = None


def _started(parent: int, initializer, initargs) -> None:  # pragma: no cover - runs in workers
    """A pool worker's first step: note its parent's pid, then run the pool's initializer."""
    global _PARENT
    _PARENT = parent
    initializer(*initargs)


def _worker_setup(cleanup_dir: str | None = None):  # pragma: no cover - runs in worker processes
    """Every worker: one BLAS thread; SIGINT ignored (the parent handles it and ends the
    workers); a watchdog thread that ends this worker (removing ``cleanup_dir``, the shared
    outputs) as soon as the parent process is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the parent's handler (inherited by fork)
    _limit_threads()
    # the pid the pool's parent had (:class:`_Pool`), not getppid() now: a parent killed while
    # this worker was starting has already been replaced by init, and would never be missed
    parent = os.getppid() if _PARENT is None else _PARENT

    def watch():
        while True:
            if os.getppid() != parent:
                if cleanup_dir:
                    shutil.rmtree(cleanup_dir, ignore_errors=True)
                os._exit(1)
            time.sleep(0.1)

    threading.Thread(target=watch, name="pkm_ked-parent-watch", daemon=True).start()


def _kill_pool(ex: ProcessPoolExecutor) -> None:
    """End a pool now: cancel what has not started, kill the workers (their running chunks
    are abandoned; SIGKILL, since a worker still starting may carry the parent's SIGTERM
    handler), reap them."""
    procs = list((getattr(ex, "_processes", None) or {}).values())
    for p in procs:
        try:
            p.kill()
        except Exception:  # noqa: BLE001 - already gone
            pass
    try:
        ex.shutdown(wait=False, cancel_futures=True)
    except Exception:  # noqa: BLE001
        pass
    deadline = time.monotonic() + 5.0
    for p in procs:
        try:
            p.join(max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()
                p.join(1.0)
        except Exception:  # noqa: BLE001
            pass


class _Pool:
    """A ProcessPoolExecutor that, on any exception in its block (an interrupt included),
    terminates its workers instead of waiting for their chunks."""

    def __init__(self, workers: int, initializer, initargs=()):
        self.ex = ProcessPoolExecutor(max_workers=workers, initializer=_started,
                                      initargs=(os.getpid(), initializer, initargs))

    def __enter__(self) -> ProcessPoolExecutor:
        return self.ex

    def __exit__(self, kind, value, tb):
        if kind is None:
            self.ex.shutdown(wait=True)
            return False
        with _signals_blocked():
            _kill_pool(self.ex)
        return False


class _signals_blocked:
    """Hold SIGINT and SIGTERM back while cleaning up (a second Ctrl-C must not leave the
    workers half-ended); they are delivered when the block ends."""

    def __enter__(self):
        self.ok = threading.current_thread() is threading.main_thread() and hasattr(signal, "pthread_sigmask")
        if self.ok:
            self.old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
        return self

    def __exit__(self, *exc):
        if self.ok:
            signal.pthread_sigmask(signal.SIG_SETMASK, self.old)
        return False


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
    if workers is not None and _clamp_workers(workers) > 1 and len(chunks) > 1:
        with _Pool(_clamp_workers(workers), _worker_setup) as ex:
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
    client = connect_scheduler(scheduler) if own else scheduler
    try:
        plan_f = client.scatter(plan, broadcast=True)
        futs = client.map(run_chunk, [plan_f] * len(chunks), chunks, [method] * len(chunks),
                          pure=False)
        index = {f.key: k for k, f in enumerate(futs)}
        # the client's own loop: a Client made with set_as_default=False (an address) is not
        # the default client that as_completed would otherwise look for ('No clients found')
        for fut in dask_completed(futs, loop=client.loop):
            k = index[fut.key]
            results[k] = fut.result()
            tick(k)
        return results
    finally:
        if own:
            client.close()


def connect_scheduler(address: str, timeout: float = DEFAULT_SCHEDULER_TIMEOUT):
    """A ``dask.distributed.Client`` of the scheduler at ``address`` (``tcp://HOST:PORT``), or
    a :class:`pkm_ked.errors.SolverError` within about ``timeout`` seconds when nothing
    answers there as a dask scheduler (refused, silent, or another kind of server)."""
    from ...errors import SolverError

    try:
        from dask.distributed import Client
    except ImportError as err:  # pragma: no cover - the optional extra
        raise SolverError("a dask scheduler was given but dask.distributed is not installed "
                          "(pip install 'pkm-ked[dask]')") from err
    if not isinstance(address, str) or "://" not in address:
        raise SolverError(f"cannot read the dask scheduler address {address!r}: expected tcp://HOST:PORT")
    box: dict = {}

    def connect():  # in a thread: a server that sends garbage must not hold us past the timeout
        try:
            box["client"] = Client(address, timeout=float(timeout), set_as_default=False)
        except BaseException as err:  # noqa: BLE001 - reported below
            box["error"] = err

    t = threading.Thread(target=connect, name="pkm_ked-dask-connect", daemon=True)
    t.start()
    t.join(float(timeout) + 1.0)
    if "client" in box:
        return box["client"]
    err = box.get("error")
    if err is None:
        why = f"no answer within {timeout:g} s"
    elif isinstance(err, (OSError, TimeoutError)) or "timed out" in str(err).lower():
        why = f"{type(err).__name__}: {str(err).splitlines()[0] if str(err) else 'no answer'}"
    else:  # MemoryError, a protocol error: something answered, but not a dask scheduler
        why = f"it does not speak the dask protocol ({type(err).__name__})"
    raise SolverError(f"cannot use the dask scheduler at {address}: {why}; is a dask scheduler "
                      f"running there? (timeout {timeout:g} s)")


# ------------------------------------------------------------------ local processes, shared outputs

def output_layout(plan, N: int) -> dict:
    """name -> (shape, dtype) of the arrays a chunk solve returns for ``plan`` (N poses)."""
    nj = len(plan.joint_keys)
    lay = {"status": ((N,), np.int8), "coords": ((N, 6), np.float64),
           "limit_joint": ((N,), np.int16), "rcond": ((N,), np.float64)}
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


def _remove_stale_shm(root: str) -> None:
    """Remove the shared directories of sweeps whose process no longer exists (a parent
    killed before its workers could clean up)."""
    try:
        names = os.listdir(root)
    except OSError:
        return
    for name in names:
        if not name.startswith(_SHM_PREFIX):
            continue
        try:
            pid = int(name[len(_SHM_PREFIX):].split("_", 1)[0])
        except ValueError:
            continue
        if pid == os.getpid():
            continue
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            shutil.rmtree(os.path.join(root, name), ignore_errors=True)
        except OSError:
            pass


_WORKER_PLAN = None


def _init_worker(plan, cleanup_dir=None):  # pragma: no cover - runs in worker processes
    """Worker set-up (:func:`_worker_setup`), and the plan received once (its compiled robot,
    home pose and lane constants then cached across this worker's chunks)."""
    global _WORKER_PLAN
    _worker_setup(cleanup_dir)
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
    workers = _clamp_workers(workers)
    _remove_stale_shm(_shm_dir())
    tmp = tempfile.mkdtemp(prefix=f"{_SHM_PREFIX}{os.getpid()}_", dir=_shm_dir())
    files = {}
    try:
        for key, (shape, dtype) in lay.items():
            path = os.path.join(tmp, key + ".bin")
            np.memmap(path, dtype=dtype, mode="w+", shape=shape).flush()
            files[key] = (path, shape, dtype)
        starts = np.concatenate([[0], np.cumsum([len(c) for c in chunks])])
        messages: dict = {}
        done = 0
        with _Pool(workers, _init_worker, (plan, tmp)) as ex:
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
        with _signals_blocked():
            shutil.rmtree(tmp, ignore_errors=True)
