"""Real-time scheduling of a process (afc_ros.system.scheduling): the CPU list syntax, priority for
every thread (those alive and those started later), and back to how it was afterwards."""

from __future__ import annotations

import os
import threading

import pytest

from afc_ros.errors import ParameterError
from afc_ros.system import scheduling
from afc_ros.system.scheduling import Scheduling

from support import fifo_allowed


def test_cpu_lists_as_taskset_writes_them():
    assert scheduling.parse_cpus("") == ()
    assert scheduling.parse_cpus("1") == (1,)
    assert scheduling.parse_cpus("0,2") == (0, 2)
    assert scheduling.parse_cpus(" 3-5, 1 ") == (1, 3, 4, 5)
    for bad in ("0-", "+1", "1_0", "1,,2", "a", "3-1", "0-100000000", "0-7:2"):
        with pytest.raises(ParameterError, match="plant_node.cpu_affinity"):
            scheduling.parse_cpus(bad, "plant_node.cpu_affinity")


def _policy(tid: int) -> tuple[int, int]:
    return os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority


@pytest.mark.skipif(not fifo_allowed(), reason="SCHED_FIFO is not permitted to this user here")
def test_priority_reaches_every_thread_and_is_undone_after_the_block():
    started = threading.Event()
    stop = threading.Event()
    tids: dict[str, int] = {}

    def worker(name: str) -> None:
        tids[name] = threading.get_native_id()
        started.set()
        stop.wait(10)

    before = threading.Thread(target=worker, args=("before",))
    before.start()
    started.wait(5)
    cpus = tuple(sorted(os.sched_getaffinity(0)))
    try:
        with scheduling.scheduled(Scheduling(priority=7, cpus=cpus[:1])) as (applied, warnings):
            assert applied == Scheduling(priority=7, cpus=cpus[:1]) and warnings == []
            started.clear()
            later = threading.Thread(target=worker, args=("later",))  # created by a SCHED_FIFO thread: inherits
            later.start()
            started.wait(5)
            for tid in (threading.get_native_id(), tids["before"], tids["later"]):
                assert _policy(tid) == (os.SCHED_FIFO, 7)
                assert tuple(os.sched_getaffinity(tid)) == cpus[:1]
        for tid in (threading.get_native_id(), tids["before"], tids["later"]):
            assert _policy(tid) == (os.SCHED_OTHER, 0)
            assert tuple(sorted(os.sched_getaffinity(tid))) == cpus
    finally:
        stop.set()


def test_a_cpu_the_process_may_not_use_is_refused_with_a_warning_and_nothing_changes():
    cpus = tuple(sorted(os.sched_getaffinity(0)))
    applied, warnings = scheduling.apply(Scheduling(cpus=(4000,)))
    assert applied == Scheduling() and len(warnings) == 1 and "CPU 4000 not available" in warnings[0]
    assert tuple(sorted(os.sched_getaffinity(0))) == cpus


def test_the_start_up_line_says_what_the_process_got():
    assert scheduling.describe(Scheduling()) == "normal scheduling"
    assert scheduling.describe(Scheduling(50, True, (1,))) == "SCHED_FIFO priority 50, memory locked, on CPU 1"
