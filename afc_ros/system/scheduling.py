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
import re
import resource
import threading
from dataclasses import dataclass
from typing import Iterator, List, Tuple

from ..errors import ParameterError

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


_CPU_RANGE = re.compile(r"^(\d+)(?:-(\d+))?$")
MAX_CPU = 4095


def parse_cpus(text: str, where: str = "cpu_affinity") -> Tuple[int, ...]:
    """``taskset -c`` list syntax without strides: ``"1"``, ``"0,2"``, ``"0-3"``; ``""`` = every CPU."""
    cpus: set[int] = set()
    if not text.strip():
        return ()
    for part in (p.strip() for p in text.split(",")):
        match = _CPU_RANGE.match(part)
        if match is None:
            raise ParameterError(f"{where}: {text!r} is not a CPU list such as '1', '0,2' or '0-3'")
        first, last = int(match.group(1)), int(match.group(2) or match.group(1))
        if last < first or last > MAX_CPU:
            raise ParameterError(f"{where}: {part!r} is not a CPU range (first <= last <= {MAX_CPU})")
        cpus.update(range(first, last + 1))
    return tuple(sorted(cpus))


def _threads() -> List[int]:
    """Thread ids of this process (all of them: the executor's, DDS's, Python's)."""
    try:
        return [int(t) for t in os.listdir("/proc/self/task")]
    except OSError:  # not Linux
        return [0]


def _each_thread(fn, *args: object) -> None:
    """``fn(tid, *args)`` for every thread; one that ended meanwhile is skipped."""
    for tid in _threads():
        try:
            fn(tid, *args)
        except ProcessLookupError:
            continue


def _memlock_unlimited() -> bool:
    """mlockall(MCL_FUTURE) under a finite RLIMIT_MEMLOCK succeeds now and makes a later
    allocation fail mid-run; only lock where the limit cannot bite (unlimited, or root)."""
    soft, _ = resource.getrlimit(resource.RLIMIT_MEMLOCK)
    return soft == resource.RLIM_INFINITY or os.geteuid() == 0


def apply(s: Scheduling) -> Tuple[Scheduling, List[str]]:
    """Apply ``s`` to every thread of this process; returns what was applied and the warnings
    (one per refusal; the refused part stays as it was)."""
    warnings: List[str] = []
    cpus: Tuple[int, ...] = ()
    if s.cpus:
        available = os.sched_getaffinity(0)
        unknown = sorted(set(s.cpus) - available)
        if unknown:
            warnings.append(f"cpu_affinity: CPU {', '.join(map(str, unknown))} not available to this process "
                            f"(it may use {', '.join(map(str, sorted(available)))}); affinity left as it was")
        else:
            _each_thread(os.sched_setaffinity, s.cpus)
            cpus = s.cpus
    priority = 0
    if s.priority > 0:
        try:
            _each_thread(os.sched_setscheduler, os.SCHED_FIFO, os.sched_param(s.priority))
            priority = s.priority
        except PermissionError:
            _each_thread(os.sched_setscheduler, os.SCHED_OTHER, os.sched_param(0))  # not half real time
            warnings.append(f"thread_priority {s.priority}: SCHED_FIFO refused by the OS; running with normal "
                            f"scheduling, so other processes can delay the loop; {HOW_TO_ALLOW}")
        else:
            if _rt_runtime() == -1:
                warnings.append(f"thread_priority {s.priority}: {RT_RUNTIME} is -1 (no RT throttling): a runaway "
                                "SCHED_FIFO thread could take a CPU from everything else")
    locked = False
    if s.lock_memory:
        if not _memlock_unlimited():
            warnings.append(f"lock_memory: RLIMIT_MEMLOCK is finite ({resource.getrlimit(resource.RLIMIT_MEMLOCK)[0]} "
                            f"bytes): memory not locked (a later allocation would fail); {HOW_TO_ALLOW}")
        elif ctypes.CDLL(None, use_errno=True).mlockall(_MCL_CURRENT | _MCL_FUTURE) != 0:
            warnings.append(f"lock_memory: mlockall refused ({os.strerror(ctypes.get_errno())}); memory may be "
                            f"paged out; {HOW_TO_ALLOW}")
        else:
            locked = True
    return Scheduling(priority, locked, cpus), warnings


@contextlib.contextmanager
def scheduled(s: Scheduling) -> Iterator[Tuple[Scheduling, List[str]]]:
    """``s`` for the duration of a block, then every thread as it was (policy, priority,
    affinity; memory unlocked if it was locked here): for a process that runs a real-time
    pipeline among other work (the run tool, a test).  Yields apply's result."""
    if s.normal:
        yield Scheduling(), []
        return
    before = {}
    for tid in _threads():
        try:
            before[tid] = (os.sched_getscheduler(tid), os.sched_getparam(tid), os.sched_getaffinity(tid))
        except ProcessLookupError:
            continue
    main = before.get(threading.get_native_id())
    applied = Scheduling()
    try:
        applied, warnings = apply(s)
        yield applied, warnings
    finally:
        for tid in _threads():  # threads started meanwhile go back to the main thread's settings
            saved = before.get(tid, main)
            if saved is None:
                continue
            policy, param, cpus = saved
            for fn, args in ((os.sched_setscheduler, (policy, param)), (os.sched_setaffinity, (cpus,))):
                try:
                    fn(tid, *args)
                except (ProcessLookupError, PermissionError):
                    pass
        if applied.lock_memory:
            ctypes.CDLL(None).munlockall()


def describe(s: Scheduling) -> str:
    """What the process runs with, for the start-up log line."""
    parts = [f"SCHED_FIFO priority {s.priority}" if s.priority else "normal scheduling"]
    if s.lock_memory:
        parts.append("memory locked")
    if s.cpus:
        parts.append(f"on CPU {','.join(map(str, s.cpus))}")
    return ", ".join(parts)


def _rt_runtime() -> int:
    try:
        with open(RT_RUNTIME) as f:
            return int(f.read())
    except (OSError, ValueError):
        return 0
