"""run_tasks: results in task order whatever the worker count, each call's own state, kept worker processes."""

from __future__ import annotations

import os

import pytest

from synergrasp.parallel import close_workers, run_tasks


def _state(offset: int) -> dict:
    return {"offset": offset, "pid": os.getpid()}


def _add(state: dict, value: int) -> tuple[int, int]:
    return value + state["offset"], state["pid"]


def _fail_on(state: dict, value: int) -> int:
    if value == state["offset"]:
        raise ValueError(f"task {value} fails")
    return value


def test_parallel_equals_serial_in_task_order_with_each_calls_own_state():
    tasks = [(k,) for k in range(12)]
    serial = run_tasks(_add, tasks, workers=1, setup=_state, setup_args=(100,))
    first = run_tasks(_add, tasks, workers=2, setup=_state, setup_args=(100,))
    second = run_tasks(_add, tasks, workers=2, setup=_state, setup_args=(1000,))  # same workers, new state
    assert [r[0] for r in first] == [r[0] for r in serial] == [k + 100 for k in range(12)]
    assert [r[0] for r in second] == [k + 1000 for k in range(12)]
    workers = {pid for _, pid in first} | {pid for _, pid in second}
    assert os.getpid() not in workers and len(workers) <= 2  # the second call ran in the kept processes
    order = []
    run_tasks(_add, tasks, workers=2, setup=_state, setup_args=(0,), on_result=lambda i, r: order.append(i))
    assert sorted(order) == list(range(12))


def test_a_failing_task_raises_and_ends_the_kept_workers():
    before = {pid for _, pid in run_tasks(_add, [(k,) for k in range(4)], workers=2, setup=_state,
                                          setup_args=(0,))}
    with pytest.raises(ValueError, match="task 3 fails"):
        run_tasks(_fail_on, [(k,) for k in range(6)], workers=2, setup=_state, setup_args=(3,))
    after = {pid for _, pid in run_tasks(_add, [(k,) for k in range(4)], workers=2, setup=_state,
                                         setup_args=(0,))}
    assert before.isdisjoint(after)  # new processes after the failure
    close_workers()


def _thread_counts(state: tuple) -> set[tuple[str, int]]:
    import scipy.linalg  # noqa: F401  (SciPy's own OpenBLAS, loaded in the task if not before)
    import sklearn.mixture  # noqa: F401  (OpenMP)
    from threadpoolctl import threadpool_info

    return {(info["internal_api"], info["num_threads"]) for info in threadpool_info()}


@pytest.mark.parametrize("workers", [1, 2])
def test_tasks_run_with_one_blas_and_openmp_thread(workers):
    """Wherever a task runs, each BLAS and OpenMP library has one thread: a threaded reduction would give other
    last bits than a serial one (and two workers of two threads each would make four busy threads on two cores)."""
    counts = set.union(*run_tasks(_thread_counts, [()] * 4, workers=workers))
    assert {api for api, _ in counts} >= {"openblas", "openmp"}
    assert {count for _, count in counts} == {1}
    if os.cpu_count() > 1:  # the caller's own libraries get their thread counts back
        from threadpoolctl import threadpool_info

        assert max(info["num_threads"] for info in threadpool_info()) > 1


def _variable(state: tuple, name: str) -> str | None:
    return os.environ.get(name)


def test_workers_see_the_environment_of_the_call(monkeypatch):
    monkeypatch.setenv("SYNERGRASP_TEST_VARIABLE", "one")
    assert run_tasks(_variable, [("SYNERGRASP_TEST_VARIABLE",)] * 2, workers=2) == ["one", "one"]
    monkeypatch.setenv("SYNERGRASP_TEST_VARIABLE", "two")  # the kept processes started with "one"
    assert run_tasks(_variable, [("SYNERGRASP_TEST_VARIABLE",)] * 2, workers=2) == ["two", "two"]


_KILLED_PARENT = """
import os, sys, time
from synergrasp.parallel import run_tasks
def nap(state, seconds):
    time.sleep(seconds)
    return os.getpid()
if __name__ == "__main__":
    print(" ".join(str(p) for p in sorted(set(run_tasks(nap, [(0.5,), (0.5,)], workers=2)))), flush=True)
    run_tasks(nap, [(60,), (60,)], workers=2)  # the parent is killed here
"""


def test_workers_end_when_their_parent_is_killed(tmp_path):
    """SIGKILL of the parent (no shutdown runs): its worker processes are gone within a few seconds."""
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "parent.py"
    script.write_text(_KILLED_PARENT)
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    workers = [int(pid) for pid in parent.stdout.readline().split()]
    assert len(workers) == 2
    time.sleep(1.0)  # the second call's naps are under way
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    deadline = time.monotonic() + 10
    alive = workers
    while alive and time.monotonic() < deadline:
        alive = [pid for pid in workers if _running(pid)]
        time.sleep(0.1)
    assert alive == []


def _running(pid: int) -> bool:

    try:
        state = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has ended (its new parent reaps it)
