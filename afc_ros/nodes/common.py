"""Small pieces the three nodes share: diagnostics, input counters, executables' main()."""

from __future__ import annotations

import collections
import gc
import importlib
import math
import signal
import sys
import threading
import time
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple

import rclpy
from rclpy.signals import SignalHandlerOptions
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType, JumpThreshold
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.publisher import Publisher

from . import qos, ros_params
from ..errors import ParameterError
from ..protocol.status import WARN, BackPressure, Status, labelled
from ..system import dds, scheduling
from .upstream import events_executor

#: SIGINT or SIGTERM arrived (run_node): a process-wide fact, so one event.  A callback that
#: blocks (AckWindow) checks it, so that a stop is never held up by a subscriber.
stop_requested = threading.Event()


def steady_clock() -> Clock:
    """A steady (wall) clock for one node's timers.  One per node, not one per process: the
    EventsExecutor manages timers per clock object and warns from 8 timers on one, which the
    in-process pipeline reached with a shared clock."""
    return Clock(clock_type=ClockType.STEADY_TIME)


def log_numerics(node: Node, implementation: str) -> None:
    """Say which numerics the node runs and, compiled, how long the kernels took to be ready
    (compiled now, or loaded from numba's cache)."""
    if implementation == "compiled":
        from ..core import compiled

        node.get_logger().info(compiled.ready().describe())
    else:
        node.get_logger().info("numerics: the reference implementation (numpy)")


def message_class(type_name: str) -> type:
    """``sensor_msgs/msg/JointState`` -> the generated Python class (what a bag's topic names:
    the recorder subscribes, the replay publishes by it)."""
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


class LoopLog:
    """A loop's notifications (``notify(kind, level, text)``) in a node's log: each kind of
    ``throttled`` (None: every kind) at most every ``period_s`` wall seconds, for what can come
    at every tick; the others each time.  Warnings and information only: an ERROR is the
    node's to act on (it stops the clock, reports at once)."""

    def __init__(self, node: Node, throttled: Optional[Sequence[str]] = None, period_s: float = 5.0) -> None:
        self._logger = node.get_logger()
        self._throttled = None if throttled is None else frozenset(throttled)
        self._period_s = period_s
        self._said: Dict[str, float] = {}  # kind -> wall time it was last logged

    def __call__(self, kind: str, level: int, text: str) -> None:
        if self._throttled is None or kind in self._throttled:
            now = time.monotonic()
            if now - self._said.get(kind, -math.inf) < self._period_s:
                return
            self._said[kind] = now
        if level == WARN:  # one call site per severity: rclpy's logger refuses a site changing it
            self._logger.warning(text)
        else:
            self._logger.info(text)


class Health:
    """Counters and a status line of one node, published on /diagnostics at about 1 Hz (wall)."""

    def __init__(self, node: Node, status: Status) -> None:
        self._node = node
        self._name = status.of(node.get_fully_qualified_name())
        self.rejected: Dict[str, int] = collections.Counter()
        self._pub = node.create_publisher(DiagnosticArray, qos.DIAGNOSTICS_TOPIC, qos.DIAGNOSTICS)
        self._throttle: Dict[str, float] = {}

    def reject(self, what: str, reason: str) -> None:
        """Count a rejected input and log it, at most once per second per reason."""
        key = f"{what}: {reason}"
        self.rejected[key] += 1
        now = time.monotonic()
        if now - self._throttle.get(key, -1e9) >= 1.0:
            self._throttle[key] = now
            self._node.get_logger().warning(f"rejected {key} ({self.rejected[key]} so far)")

    def publish(self, level: int, message: str, values: Mapping[str, object]) -> None:
        """``level``: OK, WARN or ERROR (afc_ros.protocol.status's ints; the message field is a byte)."""
        status = DiagnosticStatus(level=bytes([level]), name=self._name, message=message,
                                  hardware_id=self._node.get_name())
        items = dict(values)
        items.update({f"rejected {k}": v for k, v in self.rejected.items()})
        status.values = [KeyValue(key=k, value=_fmt(v)) for k, v in items.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self._node.get_clock().now().to_msg()
        self._pub.publish(msg)


def _fmt(v: object) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def on_time_jump_back(node: Node, callback: Callable[[int], None]) -> Any:
    """Call ``callback(delta_ns)`` (delta < 0) whenever the node's clock jumps back: with
    use_sim_time, a restarted plant or a looping replay starts /clock over.  Keep the returned
    handle as long as the node lives (rclpy drops the callback with it)."""
    threshold = JumpThreshold(min_forward=None, min_backward=Duration(nanoseconds=-1), on_clock_change=False)
    return node.get_clock().create_jump_callback(threshold, post_callback=lambda jump: callback(jump.delta.nanoseconds))


class MatchGate:
    """Has ``publisher`` matched every subscriber the graph knows of?  (Then the next sample
    reaches them all.)  A subscriber that can never match — incompatible QoS, a crashed
    process the graph still lists — must not block for ever: after ``grace_s`` with at least
    one match, the gate opens with a warning naming the topic.  ``optional``: a topic nobody
    needs to hear (no subscriber at all is fine, e.g. /clock without sim time); its grace
    period starts when a subscriber is known, matched or not.

    ``required()``: nodes (``/ns/name``) that must be listed among the subscribers too.  The
    graph learns of each subscription separately: "every known one matched" holds while the
    one that matters is not known yet (the plant's, while the recorder's is), and a volatile
    sample sent then never reaches it.  A required node not listed after ``grace_s`` (one that
    never subscribes, e.g. a bag replayed into the controller) opens the gate with a warning."""

    def __init__(self, node: Node, publisher: Publisher, grace_s: float = 2.0, optional: bool = False,
                 required: Callable[[], Sequence[str]] = lambda: ()) -> None:
        self._node, self._pub, self._grace, self._optional = node, publisher, grace_s, optional
        self._required = required
        self._first_match: Optional[float] = None
        self._first_asked: Optional[float] = None

    def _unlisted(self) -> List[str]:
        wanted = self._required()
        if not wanted:
            return []
        listed = {f"{i.node_namespace.rstrip('/')}/{i.node_name}"
                  for i in self._node.get_subscriptions_info_by_topic(self._pub.topic_name)}
        return [n for n in wanted if n not in listed]

    def _waited(self, since: Optional[float]) -> Tuple[float, bool]:
        """(when a wait began, ``since`` or now; whether grace_s has passed since then)."""
        now = time.monotonic()
        since = since or now
        return since, now - since >= self._grace

    def open(self) -> bool:
        matched = self._pub.get_subscription_count()
        known = self._node.count_subscribers(self._pub.topic_name)
        unlisted = self._unlisted()
        if unlisted:
            self._first_asked, over = self._waited(self._first_asked)
            if not over:
                return False
            self._node.get_logger().warning(
                f"{', '.join(unlisted)} not subscribed to {self._pub.topic_name} after {self._grace:g} s; "
                "sending without it", throttle_duration_sec=5.0)
        if matched >= known and (matched >= 1 or self._optional):
            return True
        if matched < 1 and not self._optional:
            self._first_match = None
            return False
        self._first_match, over = self._waited(self._first_match)
        if not over:
            return False
        self._node.get_logger().warning(
            f"{known - matched} of {known} subscribers of {self._pub.topic_name} are not matched "
            "(incompatible QoS?); going on without them")
        return True


class NamedSubscriber:
    """wait_for_node: has the named node subscribed to every one of ``publishers``, and is
    every subscriber the graph knows of matched?  A recorder started as its own process is
    discovered seconds late, and a volatile topic's first messages would miss it.

    A name without a slash is any node of that name (any namespace), ``/ns/name`` one node.
    No grace here, unlike MatchGate: a publisher's matched count does not say which
    subscriber is matched, so only "every known one matched" proves the named one is.  Once
    open it stays open (a recorder stopped later does not stop the loop)."""

    def __init__(self, node: Node, name: str, publishers: Sequence[Publisher]) -> None:
        self._node, self._publishers = node, tuple(publishers)
        self.name = name
        self.opened = not name

    def rename(self, name: str) -> None:
        """A runtime change of wait_for_node: applies while still waiting."""
        if not self.opened:
            self.name, self.opened = name, not name

    def _listed(self, infos) -> bool:
        if self.name.startswith("/"):
            return any(f"{i.node_namespace.rstrip('/')}/{i.node_name}" == self.name for i in infos)
        return any(i.node_name == self.name for i in infos)

    def missing(self) -> List[str]:
        """The topics of which the named node is not (yet) a matched subscriber."""
        out = []
        for pub in self._publishers:
            infos = self._node.get_subscriptions_info_by_topic(pub.topic_name)
            if not self._listed(infos) or pub.get_subscription_count() < len(infos):
                out.append(pub.topic_name)
        return out

    def open(self) -> bool:
        """True once the named node is a matched subscriber of every publisher; until then
        says every 5 s what is missing."""
        if not self.opened:
            missing = self.missing()
            if missing:
                self._node.get_logger().info(self.waiting(missing) + "; every subscriber listed on those topics must "
                                             "match, so one with an incompatible QoS keeps the loop waiting",
                                             throttle_duration_sec=5.0)
            else:
                self.opened = True
                self._node.get_logger().info(f"{self.name} subscribed and matched")
        return self.opened

    def waiting(self, missing: Optional[List[str]] = None) -> str:
        """The status line while closed: ``waiting for recorder_node on /clock (wait_for_node)``."""
        topics = self.missing() if missing is None else missing
        return f"waiting for {self.name} on {', '.join(topics)} (wait_for_node)"


def publisher_endpoints(node: Node, topic: str) -> List[Tuple[str, bytes]]:
    """The publishers of ``topic`` the graph knows, as (``/ns/node``, endpoint GID)."""
    return [(f"{i.node_namespace.rstrip('/')}/{i.node_name}", bytes(i.endpoint_gid))
            for i in node.get_publishers_info_by_topic(topic)]


def publisher_names(node: Node, topic: str) -> List[str]:
    """The publishers of ``topic`` the graph knows, as ``/ns/node`` (a dead process stays
    listed for its lease, about 20 s): lockstep allows exactly one per loop topic."""
    return sorted(name for name, _ in publisher_endpoints(node, topic))


class AckWindow:
    """Back-pressure for a lockstep loop being recorded: after every ``every`` ticks, wait
    until every reliable subscriber of ``publishers`` has acknowledged all they sent.

    Lockstep is a simulation: slower is acceptable, loss is not.  A reliable writer with a
    KEEP_LAST history of depth d overwrites, and so loses for a subscriber, a sample that
    subscriber has not acknowledged once d newer ones were sent.  Waiting for the
    acknowledgements every ``every`` < d ticks makes that impossible, whatever the subscriber's
    speed: a recorder that falls behind holds the loop back.  An acknowledgement means the
    sample is in the subscriber's DDS history (up to 5000 samples for a KEEP_ALL reader, Fast
    DDS's default), so a recorder may lag that far before the wait bites.  With the package's
    Fast DDS profile (system/dds.py) a wait takes about one 10 ms heartbeat; with Fast DDS's default
    3 s it would crawl.

    ``every`` = 0 turns it off (real time: it cannot slow down).  ``max_wait_s``: give up a
    wait after that long, with a warning (the reference node, which must never run out of
    horizon; None: wait as long as it takes).  A subscriber that never acknowledges (a stopped
    process still matched for its lease, about 20 s) holds the loop; after 5 s the wait says
    so; a stop request (SIGINT) ends it.  /diagnostics gets the waits that held the node
    (acknowledgements not already in) and the seconds they took.
    """

    def __init__(self, node: Node, publishers: Sequence[Publisher], every: int,
                 max_wait_s: Optional[float] = None) -> None:
        self._node, self._publishers, self.every = node, tuple(publishers), every
        self._max_wait_s = max_wait_s
        self._ticks = 0
        self.counts = BackPressure()

    def tick(self) -> None:
        """One tick's messages were published: wait for the acknowledgements when due."""
        if self.every <= 0:
            return
        self._ticks += 1
        if self._ticks >= self.every:
            self._ticks = 0
            self.wait()

    def wait(self) -> None:
        """Until every publisher's samples are acknowledged (or a stop, or ``max_wait_s``)."""
        start = time.monotonic()
        now, slice_ = Duration(nanoseconds=0), Duration(nanoseconds=50_000_000)
        pending = [pub for pub in self._publishers if not pub.wait_for_all_acked(now)]
        if not pending:
            return
        self.counts.holds += 1
        for pub in pending:
            while not pub.wait_for_all_acked(slice_):
                held = time.monotonic() - start
                if stop_requested.is_set() or not self._node.context.ok():
                    break
                if self._max_wait_s is not None and held >= self._max_wait_s:
                    self._node.get_logger().warning(
                        f"{pub.topic_name}: not acknowledged by every subscriber after {held:.1f} s; going on "
                        "(a recorder that lags further may lose messages, and says so)", throttle_duration_sec=5.0)
                    break
                if held >= 5.0:
                    self._node.get_logger().warning(
                        f"lockstep holds: {pub.topic_name} not acknowledged by every subscriber for {held:.0f} s "
                        "(a stopped subscriber stays matched for its lease, about 20 s)", throttle_duration_sec=5.0)
        self.counts.held_s += time.monotonic() - start

    def values(self) -> Dict[str, object]:
        """/diagnostics entries (none when off)."""
        if self.every <= 0:
            return {}
        return labelled(self.counts)


def loop_ack_every(lockstep: bool, wait_for_node: str) -> int:
    """The plant's and the controller's back-pressure window: every ACK_EVERY ticks in
    lockstep with a wait_for_node (recorded); none otherwise."""
    return qos.ACK_EVERY if lockstep and wait_for_node else 0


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
