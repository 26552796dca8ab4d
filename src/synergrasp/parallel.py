"""Independent tasks over worker processes: the one way synergrasp runs in parallel.

:func:`run_tasks` calls ``function(state, *task)`` for every task and returns the results in task order:

- ``workers``: None is every core of the machine, 1 runs the tasks here, in order, without a pool.
- Worker processes are started with ``spawn`` (no state inherited from the parent: safe beside threads and MuJoCo,
  the same on every platform), once, and kept for the next call with the same worker count: starting one and
  importing what the tasks need costs seconds, and a pipeline calls this many times. ``setup(*setup_args)`` runs
  once per call in each process that takes a task of it (and once here when serial) and gives the ``state`` every
  task of that call receives there (a compiled physics scene, a signed-distance grid; without a ``setup``,
  ``setup_args`` itself). ``setup`` and ``setup_args`` are pickled once per call. A worker drops the previous
  call's state when it takes a task of the next one, so tasks see nothing of earlier calls but module-level caches
  of pure functions. An exception or Ctrl-C in a call ends the kept processes.
- Results come back in task order whatever the worker count and the completion order. A task must depend on its own
  inputs and the state only; then the output does not depend on the number of workers (tests compare the two).
- Tasks run with one BLAS and OpenMP thread, in a worker and here alike: a threaded reduction sums in another order
  than a serial one (the last bits of a result would depend on where it ran), and two workers with two BLAS threads
  each would make four busy threads on two cores.
- A worker ends within :data:`ORPHAN_POLL` seconds of the process that started it, so a parent killed with SIGKILL
  leaves no worker running.
- ``progress(done, total)`` after each task finishes, ``on_result(index, result)`` too (checkpoints); on an
  exception or Ctrl-C in the parent the pending tasks are cancelled and it propagates.

:func:`run_ray_tasks` runs the same tasks on a Ray cluster (``pip install 'synergrasp[ray]'``) through Ray's task
API: one CPU a task, the state set up once per worker process and call as here, a task whose worker dies retried
(:data:`RAY_RETRIES` times), the results in task order, the connection kept from one call to the next.
"""

from __future__ import annotations

import contextlib
import itertools
import multiprocessing
import os
import pickle
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from synergrasp._validation import check_workers

_STATE: dict[str, Any] = {}  # in a worker process: the call whose state it holds, and that state
_POOL: dict[str, Any] = {}  # in the parent: the kept worker processes, their count and the environment they got
_CALLS = itertools.count()


THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
"""The environment variables that set the thread count of the BLAS and OpenMP libraries a process loads."""


def _one_thread_per_library() -> Any:
    """One thread for each BLAS and OpenMP library of this process, those loaded now (threadpoolctl) and those
    loaded later (they read :data:`THREAD_VARIABLES` as they load); returns the threadpoolctl limiter (its
    ``restore_original_limits()`` undoes the first part)."""
    from threadpoolctl import threadpool_limits

    os.environ.update(dict.fromkeys(THREAD_VARIABLES, "1"))
    return threadpool_limits(limits=1)


@contextlib.contextmanager
def _one_thread_here() -> Iterator[None]:
    """Tasks run in this process: :func:`_one_thread_per_library` while they run. The libraries loaded before get
    their thread counts back after, and the environment its variables; one first loaded by a task keeps its one
    thread."""
    saved = {name: os.environ.get(name) for name in THREAD_VARIABLES}
    limits = _one_thread_per_library()
    try:
        yield
    finally:
        limits.restore_original_limits()
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def _run_in_worker(call: int, shared: bytes, function: Callable[..., Any], task: tuple) -> Any:
    if "call" not in _STATE:
        _one_thread_per_library()  # for good, from the first task this worker takes (a pool's or Ray's)
    if _STATE.get("call") != call:
        _STATE.clear()  # the previous call's state goes before this call's is made
        setup, setup_args = pickle.loads(shared)
        _STATE["state"] = setup_args if setup is None else setup(*setup_args)
        _STATE["call"] = call
    return function(_STATE["state"], *task)


ORPHAN_POLL = 0.5
"""[s] between a worker's checks that the process that started it is still there."""


def _start_worker(parent: int) -> None:
    """In a worker, as it starts: Ctrl-C ignored, and a thread that ends the worker at once when its parent is gone.

    Ctrl-C at a terminal reaches the whole process group; the parent ends the run and its workers, and a worker
    that took the KeyboardInterrupt too would print its own traceback. The thread ends a worker whose parent was
    killed with SIGKILL, say (the pool's shutdown never ran), or ended while the worker was still in a task; a
    thread rather than the kernel's parent-death signal, which Linux sends when the parent *thread* ends."""
    import signal
    import threading
    import time

    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(ORPHAN_POLL)
        os._exit(1)

    threading.Thread(target=watch, name="synergrasp-orphan-watch", daemon=True).start()


def _pool(workers: int) -> ProcessPoolExecutor:
    """The kept pool of ``workers`` spawned processes (made here, or remade for another count or after the
    environment changed: a process keeps the environment it started with)."""
    if _POOL.get("workers") != workers or _POOL.get("environ") != os.environ:
        _close_pool()
        _POOL["pool"] = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                            initializer=_start_worker, initargs=(os.getpid(),))
        _POOL["workers"], _POOL["environ"] = workers, dict(os.environ)
    return _POOL["pool"]


def close_workers() -> None:
    """End the kept worker processes (the next parallel call starts new ones; their pending tasks are cancelled)
    and the connection to a Ray cluster (its workers for this process end with it)."""
    _close_pool()
    disconnect_ray()


def _close_pool() -> None:
    pool = _POOL.pop("pool", None)
    _POOL.clear()
    if pool is not None:
        pool.shutdown(wait=False, cancel_futures=True)


def disconnect_ray() -> None:
    """End this process's connection to a Ray cluster, if it has one (its workers for this process end with it)."""
    if _RAY.pop("address", None) is not None:
        import ray

        ray.shutdown()


def run_tasks(function: Callable[..., Any], tasks: Sequence[tuple], *, workers: int | None = None,
              setup: Callable[..., Any] | None = None, setup_args: tuple = (),
              progress: Callable[[int, int], None] | None = None,
              on_result: Callable[[int, Any], None] | None = None) -> list[Any]:
    """``[function(state, *task) for task in tasks]``, spread over ``workers`` processes (see the module docstring).

    Args:
        function: a module-level function (it is pickled by name); its first argument is the process's state.
        tasks: the argument tuples, one per task.
        workers: processes (None: all cores; 1: here).
        setup: makes the state from ``setup_args`` once per process (None: the state is ``setup_args``).
        progress: called as ``progress(done, len(tasks))`` after each finished task.
        on_result: called as ``on_result(index, result)`` after each finished task, in completion order.
    """
    workers = check_workers(workers)
    total = len(tasks)
    results: list[Any] = [None] * total

    def finished(index: int, result: Any, done: int) -> None:
        results[index] = result
        if on_result is not None:
            on_result(index, result)
        if progress is not None:
            progress(done, total)

    if workers == 1 or total <= 1:
        with _one_thread_here():
            state = setup_args if setup is None else setup(*setup_args)
            for index, task in enumerate(tasks):
                finished(index, function(state, *task), index + 1)
        return results
    pool, call, shared = _pool(workers), next(_CALLS), pickle.dumps((setup, setup_args))
    try:
        futures = {pool.submit(_run_in_worker, call, shared, function, tuple(task)): index
                   for index, task in enumerate(tasks)}
        for done, future in enumerate(as_completed(futures), start=1):
            finished(futures[future], future.result(), done)
    except BaseException:
        _close_pool()
        raise
    return results


RAY_CONNECT_TIMEOUT = 5.0
"""[s] the longest a Ray head's address may take to accept a connection."""
RAY_RETRIES = 3
"""How many times Ray runs a task again whose worker process died (a killed or lost node)."""
_RAY_TASK: dict[str, Any] = {}  # the remote function, made once Ray is imported
_RAY: dict[str, str] = {}  # the address of the cluster this process is connected to as a driver


def _ray_task(ray: Any) -> Any:
    if "task" not in _RAY_TASK:
        @ray.remote(num_cpus=1, max_retries=RAY_RETRIES, retry_exceptions=False)
        def synergrasp_task(call: str, shared: bytes, function: Callable[..., Any], task: tuple) -> Any:
            return _run_in_worker(call, shared, function, task)

        _RAY_TASK["task"] = synergrasp_task
    return _RAY_TASK["task"]


def ray_address(address: str) -> str:
    """``address`` (``auto``: ``RAY_ADDRESS``, else the cluster this machine started last) as ``HOST:PORT``, once a
    connection to it is accepted: ``ray.init`` would wait minutes for a head that is not there.

    Raises:
        InvalidParameterError: not an address, or nothing listens there.
    """
    import socket

    from synergrasp.errors import InvalidParameterError

    given = address
    if address == "auto":
        current = Path(os.environ.get("RAY_TMPDIR", "/tmp")) / "ray" / "ray_current_cluster"
        address = os.environ.get("RAY_ADDRESS") or (current.read_text().strip() if current.is_file() else "")
        if not address:
            raise InvalidParameterError("no Ray cluster runs on this machine (ray start --head) and RAY_ADDRESS is "
                                        "not set")
    host, _, port = address.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit():
        raise InvalidParameterError(f"a Ray address is 'auto' or HOST:PORT. Got {given!r}.")
    try:
        socket.create_connection((host, int(port)), timeout=RAY_CONNECT_TIMEOUT).close()
    except OSError as error:
        raise InvalidParameterError(f"no Ray cluster at {address!r} ({error.strerror or error})") from None
    return f"{host}:{port}"


def run_ray_tasks(function: Callable[..., Any], tasks: Sequence[tuple], *, address: str,
                  setup: Callable[..., Any] | None = None, setup_args: tuple = (),
                  progress: Callable[[int, int], None] | None = None,
                  on_result: Callable[[int, Any], None] | None = None) -> list[Any]:
    """:func:`run_tasks` on the Ray cluster at ``address`` (``auto``: the one this machine runs, or
    ``RAY_ADDRESS``'s; ``HOST:PORT`` of a head node). This process connects as its driver and stays connected, as
    the local pool is kept: the cluster's worker processes for this driver, with what they imported, serve its next
    calls until :func:`disconnect_ray` (or :func:`close_workers`, a call to another address, an exception).

    Raises:
        DependencyError: Ray is not installed. InvalidParameterError: no cluster answers at ``address``.
    """
    import logging
    import uuid

    from synergrasp.errors import DependencyError, InvalidParameterError

    try:
        import ray
    except ImportError:
        raise DependencyError("Ray is not installed: pip install 'synergrasp[ray]'") from None
    address = ray_address(address)
    if _RAY.get("address") != address or not ray.is_initialized():
        disconnect_ray()
        try:
            ray.init(address=address, logging_level=logging.WARNING, log_to_driver=False, ignore_reinit_error=True)
        except (ConnectionError, ValueError) as error:
            raise InvalidParameterError(f"no Ray cluster at {address!r}: {' '.join(str(error).split())}") from None
        _RAY["address"] = address
    total = len(tasks)
    results: list[Any] = [None] * total
    pending: dict[Any, int] = {}
    try:
        call, shared = str(uuid.uuid4()), ray.put(pickle.dumps((setup, setup_args)))  # a call id unique in the cluster
        remote = _ray_task(ray)
        pending.update({remote.remote(call, shared, function, tuple(task)): index
                        for index, task in enumerate(tasks)})
        done = 0
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            index = pending.pop(ready[0])
            results[index] = ray.get(ready[0])
            done += 1
            if on_result is not None:
                on_result(index, results[index])
            if progress is not None:
                progress(done, total)
    except BaseException:
        for reference in pending:
            ray.cancel(reference, force=True)
        disconnect_ray()
        raise
    return results
