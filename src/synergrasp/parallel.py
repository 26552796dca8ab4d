"""Independent tasks over worker processes: the one way synergrasp runs in parallel.

:func:`run_tasks` calls ``function(state, *task)`` for every task and returns the results in task order:

- ``workers``: None is every core of the machine, 1 runs the tasks here, in order, without a pool.
- Worker processes are started with ``spawn`` (no state inherited from the parent: safe beside threads and MuJoCo,
  the same on every platform). ``setup(*setup_args)`` runs once in each process (and once here when serial) and
  gives the ``state`` every task of that process receives (a compiled physics scene, a signed-distance grid; without
  a ``setup``, ``setup_args`` itself), so what the tasks share is sent once per process, not once per task.
- Results come back in task order whatever the worker count and the completion order. A task must depend on its own
  inputs and the state only; then the output does not depend on the number of workers (tests compare the two).
- ``progress(done, total)`` after each task finishes, ``on_result(index, result)`` too (checkpoints); on an
  exception or Ctrl-C in the parent the pending tasks are cancelled and it propagates.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from synergrasp._validation import check_workers

_STATE: dict[str, Any] = {}  # a worker process's state, made by its setup


def _setup_worker(setup: Callable[..., Any] | None, setup_args: tuple) -> None:
    _STATE["state"] = setup_args if setup is None else setup(*setup_args)


def _run_in_worker(function: Callable[..., Any], task: tuple) -> Any:
    return function(_STATE["state"], *task)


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
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(workers, total), mp_context=context, initializer=_setup_worker,
                             initargs=(setup, setup_args)) as pool:
        futures = {pool.submit(_run_in_worker, function, tuple(task)): index for index, task in enumerate(tasks)}
        try:
            for done, future in enumerate(as_completed(futures), start=1):
                finished(futures[future], future.result(), done)
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
    return results
