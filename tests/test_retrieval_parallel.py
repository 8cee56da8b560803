"""retrieval.parallel.process_map: every task once, serial or pooled, and a dying worker named."""

from __future__ import annotations

import os
import signal

import pytest

from retrieval.parallel import WorkerDiedError, process_map


def square(x: int) -> int:
    return x * x


def fail_on_three(x: int) -> int:
    if x == 3:
        raise ValueError("three")
    return x


def die_on_two(x: int) -> int:
    if x == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    return x


TASKS = [(str(i), (i,)) for i in range(6)]


def test_serial_runs_in_order_and_pooled_gives_the_same_results():
    serial = list(process_map(square, TASKS, jobs=1))
    assert serial == [(str(i), i * i) for i in range(6)]
    assert dict(process_map(square, TASKS, jobs=2)) == dict(serial)


def test_an_exception_of_the_function_reaches_the_caller():
    with pytest.raises(ValueError, match="three"):
        list(process_map(fail_on_three, TASKS, jobs=1))
    with pytest.raises(ValueError, match="three"):
        list(process_map(fail_on_three, TASKS, jobs=2))


def test_a_task_whose_worker_dies_again_alone_is_named():
    # (the indexer's on_death record of such a task: tests/robustness/test_batch.py)
    tasks = [(str(i), (i,)) for i in range(4)]
    with pytest.raises(WorkerDiedError, match="task 2"):
        list(process_map(die_on_two, tasks, jobs=2))
