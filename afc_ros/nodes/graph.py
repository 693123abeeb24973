"""What only the DDS graph can tell a node: whether the subscribers of a sample can receive it
(MatchGate), whether a named node has subscribed (NamedSubscriber), who publishes on a topic."""

from __future__ import annotations

import time
from typing import Callable, List, Optional, Sequence, Tuple

from rclpy.node import Node
from rclpy.publisher import Publisher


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
