"""The process around a node: main() of an executable (run_node: refuse a bad parameter, spin,
stop cleanly on SIGINT/SIGTERM), its real-time scheduling, the heap frozen for the loop, and
what it sent delivered before it goes."""

from __future__ import annotations

import gc
import signal
import sys
import threading
import time
from typing import Any, Callable, Optional, Sequence

import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from . import ros_params
from ..errors import ParameterError
from ..system import dds, scheduling
from .upstream import events_executor


#: SIGINT or SIGTERM arrived (run_node): a process-wide fact, so one event.  A callback that
#: blocks (AckWindow) checks it, so that a stop is never held up by a subscriber.
stop_requested = threading.Event()


def deliver_sent(node: Node, timeout_s: float = 1.0) -> None:
    """Before a node goes: wait (at most ``timeout_s`` in all) until every reliable subscriber
    acknowledged what the node's publishers sent.  A plant stopped with Ctrl-C otherwise takes
    its last states with it: the controller had them, a slower recorder not yet, and DDS
    reports no loss for a writer that is gone."""
    deadline = time.monotonic() + timeout_s
    unacknowledged = []
    for pub in list(node.publishers):
        left = max(deadline - time.monotonic(), 0.0)
        if not pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
            unacknowledged.append(pub.topic_name)
    if unacknowledged:
        node.get_logger().warning("stopping with messages not acknowledged by every subscriber on "
                                  + ", ".join(unacknowledged))


def settle_heap() -> None:
    """Before the loop starts: collect, then move every object alive now (rclpy, numpy, numba,
    the messages' classes) out of the cyclic collector's reach (gc.freeze).  A full collection
    otherwise walks that whole heap every so often, a pause of milliseconds in a 1 ms loop; the
    loop's own garbage is acyclic and goes by reference counting."""
    gc.collect()
    gc.freeze()


def release_heap() -> None:
    """Undo settle_heap once the loop is over: what it froze may be collected again."""
    gc.unfreeze()
    gc.collect()


def apply_scheduling(node: Node, wanted: scheduling.Scheduling) -> None:
    """Give the process the node's scheduling (afc_ros.system.scheduling) and say what it got: one
    info line when real time is on, one warning per refusal (the node runs on)."""
    if wanted.normal:
        return
    got, warnings = scheduling.apply(wanted)
    for warning in warnings:
        node.get_logger().warning(warning)
    node.get_logger().info(f"process scheduling: {scheduling.describe(got)}")


def loop_scheduling(node: Node, wanted: scheduling.Scheduling, lockstep: bool) -> scheduling.Scheduling:
    """A loop node's scheduling: as configured in real time; in lockstep, which runs as fast as
    it can, without SCHED_FIFO and memory locking (a lockstep pair at real-time priority would
    take the CPU from everything else), said once."""
    if not lockstep or (wanted.priority == 0 and not wanted.lock_memory):
        return wanted
    node.get_logger().warning("lockstep: thread_priority and lock_memory are for realtime mode; normal scheduling")
    return scheduling.Scheduling(cpus=wanted.cpus)


def run_node(factory: Callable[..., Node], args: Optional[Sequence[str]] = None, *,
             executor: Optional[Callable[[], Any]] = None, until: Optional[Callable[[], bool]] = None,
             on_stop: Optional[Callable[[Node, Any], None]] = None,
             schedule: Optional[Callable[[Node], scheduling.Scheduling]] = None,
             report: Optional[Callable[[Node], None]] = None,
             executor_for: Optional[Callable[[Node], Callable[[], Any]]] = None) -> int:
    """main() of an executable: refuse to start on a bad parameter, spin, stop cleanly.

    ``factory(params_files=...)`` makes the node, given the command line's --params-file files
    (its NodeParameters checks their sections for misplaced keys).  ``executor``: a factory for
    another executor than the EventsExecutor (the recorder needs MessageInfo, which only the
    classic executors deliver); ``executor_for(node)``: the same, decided by the node (the plant,
    by its command_source).  ``until``: also stop
    when it returns True (a replay at its end).  ``on_stop(node, executor)``: last work
    before the node is destroyed (the recorder drains what DDS still holds).  ``schedule(node)``:
    the process's scheduling (thread_priority & co.), applied once the node and its DDS threads
    exist and before the executor's (which inherit it).  ``report(node)``: the node's last
    /diagnostics, after ``on_stop``, so that a recorder still running records the final counters
    (the 1 Hz report can be a second old).  Fast DDS gets the package's profiles (system/dds.py) before
    ``rclpy.init``.

    SIGINT and SIGTERM only set a flag: the loop then stops the executor, reports, lets what
    the node sent reach its subscribers (deliver_sent), and destroys the node before the context goes
    down, so no callback ever runs on a dead context.
    """
    stop = stop_requested
    stop.clear()  # a process may run several nodes one after the other
    for sig in (signal.SIGINT, signal.SIGTERM):  # before the node exists: a stop during start-up is clean too
        signal.signal(sig, lambda *_: stop.set())
    dds.configure()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    files = ros_params.params_files(sys.argv if args is None else args)
    try:
        node = factory(params_files=files)
    except ParameterError as exc:
        rclpy.logging.get_logger("afc_ros").fatal(f"refusing to start: {exc}")
        rclpy.try_shutdown()
        return 2
    spinner = None
    try:
        if schedule is not None:
            apply_scheduling(node, schedule(node))
        settle_heap()
        spinner = (executor_for(node) if executor_for is not None else executor or events_executor)()
        spinner.add_node(node)
        # spin_once in a loop, not spin(): rclpy 7.1's EventsExecutor.spin() starves timers.
        while not stop.is_set() and rclpy.ok() and not (until and until()):
            spinner.spin_once(timeout_sec=0.1)
        if on_stop is not None and rclpy.ok():
            on_stop(node, spinner)
        if report is not None and rclpy.ok():
            report(node)
        if rclpy.ok():
            deliver_sent(node)
    finally:
        if spinner is not None:
            spinner.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
