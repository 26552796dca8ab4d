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
- ``progress(done, total)`` after each task finishes, ``on_result(index, result)`` too (checkpoints); on an
  exception or Ctrl-C in the parent the pending tasks are cancelled and it propagates.
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
import pickle
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from synergrasp._validation import check_workers

_STATE: dict[str, Any] = {}  # in a worker process: the call whose state it holds, and that state
_POOL: dict[str, Any] = {}  # in the parent: the kept worker processes, their count and the environment they got
_CALLS = itertools.count()


def _run_in_worker(call: int, shared: bytes, function: Callable[..., Any], task: tuple) -> Any:
    if _STATE.get("call") != call:
        _STATE.clear()  # the previous call's state goes before this call's is made
        setup, setup_args = pickle.loads(shared)
        _STATE["state"] = setup_args if setup is None else setup(*setup_args)
        _STATE["call"] = call
    return function(_STATE["state"], *task)


def _pool(workers: int) -> ProcessPoolExecutor:
    """The kept pool of ``workers`` spawned processes (made here, or remade for another count or after the
    environment changed: a process keeps the environment it started with)."""
    if _POOL.get("workers") != workers or _POOL.get("environ") != os.environ:
        close_workers()
        _POOL["pool"] = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
        _POOL["workers"], _POOL["environ"] = workers, dict(os.environ)
    return _POOL["pool"]


def close_workers() -> None:
    """End the kept worker processes (the next parallel call starts new ones); their pending tasks are cancelled."""
    pool = _POOL.pop("pool", None)
    _POOL.clear()
    if pool is not None:
        pool.shutdown(wait=False, cancel_futures=True)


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
        close_workers()
        raise
    return results
