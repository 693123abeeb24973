"""Real-time scheduling of a process, as ros2_control's controller_manager does it for its loop.

A 1 kHz loop split over processes (plant, controller, recorder) runs on DDS threads as much
as on the executor: a state reaches the controller through the DDS receive threads that
``rclpy.init`` and node creation started, the command goes back the same way.  On a shared
machine a busy process preempts any of them for milliseconds.  So the priority goes to every
thread of the process, not only the one that spins:

* ``priority`` > 0: SCHED_FIFO at that priority for every thread alive when it is applied
  (the executor's, the DDS threads), and for every thread created later by one of them (Linux
  threads inherit their creator's policy: the recorder's writer, the executor's own threads).
  0: normal scheduling (SCHED_OTHER), the default.
* ``lock_memory``: ``mlockall(MCL_CURRENT | MCL_FUTURE)``, no page fault in the loop.
* ``cpus``: CPU affinity of every thread (``taskset``'s list syntax in the parameter).

Where the OS refuses (no rtprio limit, no CAP_SYS_NICE, a container without the flag), the
process runs on with normal scheduling and :func:`apply` returns one warning saying how to
allow it.  Nothing here spins: the loops are timers and DDS callbacks, and the kernel's RT
throttling (``/proc/sys/kernel/sched_rt_runtime_us``, 95 % by default) bounds what SCHED_FIFO
threads may take; :func:`apply` warns if it is off.

No rclpy import: the nodes log what :func:`apply` returns.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
from dataclasses import dataclass
from typing import Iterator, List, Sequence, Tuple

from .params import ParameterError

HOW_TO_ALLOW = ("allow it with an rtprio limit ('@realtime - rtprio 99' and '@realtime - memlock unlimited' in "
                "/etc/security/limits.conf, the user in group realtime, then log in again), CAP_SYS_NICE "
                "(systemd: AmbientCapabilities=CAP_SYS_NICE CAP_IPC_LOCK), or in a container "
                "--cap-add=SYS_NICE --ulimit rtprio=99 --ulimit memlock=-1")
RT_RUNTIME = "/proc/sys/kernel/sched_rt_runtime_us"
_MCL_CURRENT, _MCL_FUTURE = 1, 2


@dataclass(frozen=True)
class Scheduling:
    """How a node's process is scheduled (parameters thread_priority, lock_memory, cpu_affinity)."""

    priority: int = 0
    lock_memory: bool = False
    cpus: Tuple[int, ...] = ()  # () = every CPU

    @property
    def normal(self) -> bool:
        return self.priority == 0 and not self.lock_memory and not self.cpus


def parse_cpus(text: str, where: str = "cpu_affinity") -> Tuple[int, ...]:
    """``taskset -c`` syntax: ``"1"``, ``"0,2"``, ``"0-3"``; ``""`` = every CPU."""
    cpus: set[int] = set()
    for part in filter(None, (p.strip() for p in text.split(","))):
        low, _, high = part.partition("-")
        try:
            first, last = int(low), int(high or low)
        except ValueError:
            raise ParameterError(f"{where}: {text!r} is not a CPU list such as '1', '0,2' or '0-3'") from None
        if first < 0 or last < first:
            raise ParameterError(f"{where}: {part!r} is not a CPU range (first <= last, both >= 0)")
        cpus.update(range(first, last + 1))
    return tuple(sorted(cpus))


def _threads() -> List[int]:
    """Thread ids of this process (all of them: the executor's, DDS's, Python's)."""
    try:
        return [int(t) for t in os.listdir("/proc/self/task")]
    except OSError:  # not Linux
        return [0]


def apply(s: Scheduling) -> List[str]:
    """Apply ``s`` to every thread of this process; returns the warnings (empty: all applied)."""
    warnings: List[str] = []
    threads = _threads()
    if s.cpus:
        available = os.sched_getaffinity(0)
        unknown = sorted(set(s.cpus) - available)
        if unknown:
            warnings.append(f"cpu_affinity: CPU {', '.join(map(str, unknown))} not available to this process "
                            f"(it may use {', '.join(map(str, sorted(available)))}); affinity left as it was")
        else:
            for tid in threads:
                _quietly(os.sched_setaffinity, tid, s.cpus)
    if s.priority > 0:
        try:
            for tid in threads:
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(s.priority))
        except PermissionError:
            for tid in threads:  # back to normal: no process half at real-time priority
                _quietly(os.sched_setscheduler, tid, os.SCHED_OTHER, os.sched_param(0))
            warnings.append(f"thread_priority {s.priority}: SCHED_FIFO refused by the OS; running with normal "
                            f"scheduling, so other processes can delay the loop; {HOW_TO_ALLOW}")
        else:
            if _rt_runtime() == -1:
                warnings.append(f"thread_priority {s.priority}: {RT_RUNTIME} is -1 (no RT throttling): a runaway "
                                "SCHED_FIFO thread could take a CPU from everything else")
    if s.lock_memory:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.mlockall(_MCL_CURRENT | _MCL_FUTURE) != 0:
            err = ctypes.get_errno()
            warnings.append(f"lock_memory: mlockall refused ({os.strerror(err)}); memory may be paged out; "
                            f"{HOW_TO_ALLOW}")
    return warnings


def restore_normal(cpus: Sequence[int] = ()) -> None:
    """Every thread back to SCHED_OTHER (and to ``cpus``, if given), memory unlocked."""
    for tid in _threads():
        _quietly(os.sched_setscheduler, tid, os.SCHED_OTHER, os.sched_param(0))
        if cpus:
            _quietly(os.sched_setaffinity, tid, cpus)
    ctypes.CDLL(None).munlockall()


@contextlib.contextmanager
def scheduled(s: Scheduling) -> Iterator[List[str]]:
    """``s`` for the duration of a block, then normal scheduling again: for a process that runs
    a real-time pipeline among other work (the run tool, a test).  Yields apply's warnings."""
    if s.normal:
        yield []
        return
    before = tuple(sorted(os.sched_getaffinity(0)))
    try:
        yield apply(s)
    finally:
        restore_normal(before)


def describe(s: Scheduling) -> str:
    """What the process runs with, for the start-up log line."""
    parts = [f"SCHED_FIFO priority {s.priority}" if s.priority else "normal scheduling"]
    if s.lock_memory:
        parts.append("memory locked")
    if s.cpus:
        parts.append(f"on CPU {','.join(map(str, s.cpus))}")
    return ", ".join(parts)


def current_priority() -> int:
    """SCHED_FIFO priority of the calling thread (0: not real time)."""
    return os.sched_getparam(0).sched_priority if os.sched_getscheduler(0) == os.SCHED_FIFO else 0


def _rt_runtime() -> int:
    try:
        with open(RT_RUNTIME) as f:
            return int(f.read())
    except (OSError, ValueError):
        return 0


def _quietly(fn, *args: object) -> None:
    """A thread may end between listing and setting it: that is not an error."""
    try:
        fn(*args)
    except (ProcessLookupError, PermissionError):
        pass


def thread_policies() -> Sequence[Tuple[int, int, int]]:
    """(tid, policy, priority) of every thread: what a test or the bench checks."""
    out = []
    for tid in _threads():
        try:
            out.append((tid, os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority))
        except ProcessLookupError:
            continue
    return out
