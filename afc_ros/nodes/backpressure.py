"""The lockstep back-pressure: a loop node waits, every ACK_EVERY ticks, until every reliable
subscriber acknowledged what it sent (a recorder that lags slows the loop, never loses)."""

from __future__ import annotations

import time
from typing import Dict, Optional, Sequence

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.publisher import Publisher

from . import qos
from ..protocol.status import BackPressure, labelled
from .process import stop_requested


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
