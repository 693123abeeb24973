"""recorder_node: records topics into a rosbag2-layout MCAP bag (what ``ros2 bag record -s mcap`` does).

* Serialized CDR straight from the subscription (``raw=True``): nothing is deserialised.
* Topics whose type and QoS this package defines (``qos.PUBLISHED``) are subscribed in
  the constructor, before any publisher exists, so no early message is missed; any other
  topic is subscribed as soon as discovery shows it, with a QoS adapted to its publishers
  (reliable / transient-local only if every publisher offers it), as rosbag2 adapts.
* ``log_time`` is the receive time on the node's clock (sim time with ``use_sim_time``),
  ``publish_time`` the DDS source timestamp where rclpy hands it over (the executable's
  SingleThreadedExecutor); rclpy 7.1's EventsExecutor cannot deliver MessageInfo
  ("SystemError: null argument to internal routine"), so in-process under it publish_time =
  log_time, as rosbag2 before Iron wrote.
* Received and written messages are counted per topic, published on /diagnostics and logged
  at the end; a write error is counted and logged, never ignored.
* The bag is finalised by ``close()`` (destroy_node; the executable does it on Ctrl-C and
  SIGTERM).  After a SIGKILL, ``python -m afc_ros.bag recover BAG`` restores everything up to
  the last chunk written, and a chunk is closed at least every ``flush_interval`` seconds.
"""

from __future__ import annotations

import datetime
import struct
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple

from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from . import qos
from ..bag import coverage as cov
from ..bag.metadata import Duration, QosProfile
from ..bag.msgdef import starts_with_stamp
from ..bag.writer import BagWriter, TopicInfo, qos_profile
from ..configuration.schema import RecorderConfig
from ..errors import ParameterError
from ..protocol.status import ERROR, OK, Status, topic_counter
from .clocks import steady_clock
from .health import Health
from .process import run_node
from .qos import message_class
from .ros_params import NodeParameters

DISCOVERY_PERIOD_S = 0.1
#: Messages taken from one subscription per callback: rclpy's SingleThreadedExecutor rebuilds
#: its wait set for every message it hands over, which costs more than recording one; taking
#: what else is queued at once makes a backlog cheaper to clear instead of dearer.
BATCH = 256


def qos_document(profile: QoSProfile) -> QosProfile:
    """An rclpy QoS profile in rosbag2's metadata form."""
    def duration(d) -> Optional[Duration]:
        ns = d.nanoseconds
        return None if ns == 0 or ns >= 9223372036854775807 else Duration(sec=ns // 10**9, nsec=ns % 10**9)

    return qos_profile(
        reliability=profile.reliability.name.lower(), durability=profile.durability.name.lower(),
        history=profile.history.name.lower(), depth=profile.depth, deadline=duration(profile.deadline),
        lifespan=duration(profile.lifespan), liveliness=profile.liveliness.name.lower(),
        liveliness_lease_duration=duration(profile.liveliness_lease_duration))


def adapted_qos(offered: Sequence[QoSProfile]) -> QoSProfile:
    """A subscription QoS every offered profile can serve, and as strong as they all allow
    (reliable, transient-local only if all are), with KEEP_ALL: a moment of recorder lag (a
    chunk being compressed) never overwrites a sample in the reader's history; a reliable
    publisher is held back instead."""
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    latched = all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    return QoSProfile(history=HistoryPolicy.KEEP_ALL,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


@dataclass
class TopicCounts:
    received: int = 0
    written: int = 0
    lost: int = 0  # samples DDS reports as never delivered (a publisher overwrote them unacknowledged)
    gaps: int = 0  # samples missing from the one publisher's sequence numbers, reported or not
    last_seq: Optional[int] = None  # the one publisher's latest publication sequence number
    single: bool = False  # reliable, and exactly one publisher matched: its sequence numbers are the topic's

    @property
    def missing(self) -> int:
        """Never received: DDS's loss events, or the sequence's gaps where they say more (a
        sample dropped on the way with no event, as seen with both cores saturated)."""
        return max(self.lost, self.gaps)

    def follow(self, single: bool) -> None:
        """Whether the sequence numbers are followed (reliable, one publisher); a change of
        publishers starts over (a new publisher's first number is not a gap)."""
        self.single, self.last_seq = single, None

    def sequence(self, seq: Optional[int]) -> int:
        """Follow the publisher's sequence number; returns how many it skipped.  Only with one
        reliable publisher (two interleave; best effort may drop by design) and from the
        second message (a late match is no loss); a number going back is a restarted publisher."""
        if seq is None or not self.single:
            self.last_seq = None
            return 0
        last, self.last_seq = self.last_seq, seq
        if last is None or seq <= last:
            return 0
        self.gaps += seq - last - 1
        return seq - last - 1


def bag_path(template: str, now: Optional[datetime.datetime] = None) -> Path:
    stamp = (now or datetime.datetime.now()).strftime("%Y_%m_%d-%H_%M_%S")
    return Path(template.replace("{stamp}", stamp))


class RecorderNode(Node):
    """Records the configured topics until ``close()``.

    ``message_info``: subscribe with callbacks taking MessageInfo (publish_time = source
    timestamp); only under an executor that supports it (not EventsExecutor in rclpy 7.1).
    ``custom_data``: extra key/values for metadata.yaml (the run tool names the scenario).
    """

    def __init__(self, *, message_info: bool = False, custom_data: Optional[Mapping[str, str]] = None,
                 params_files: Sequence[str] = (), **kwargs) -> None:
        super().__init__("recorder_node", **kwargs)
        self.steady = steady_clock()  # wall-clock timers (diagnostics, polling)
        self.params = NodeParameters(self, RecorderConfig, params_files)
        c = self.params.config
        self.counts: Dict[str, TopicCounts] = {}
        self.subscriptions_by_topic: Dict[str, Tuple[Any, QoSProfile]] = {}  # name -> (subscription, its QoS)
        self.coverage: Dict[str, cov.Coverage] = {}
        self._message_info = message_info
        self._pending: List[str] = []  # resolved names waiting for discovery
        self._closed = False
        self._last_error: Dict[str, float] = {}
        try:
            topics = [self.resolve_topic_name(name) for name in c.topics]
        except Exception as exc:  # rclpy's InvalidTopicNameException and kin: one clear line
            raise ParameterError(f"recorder_node.topics: not a valid topic name: {exc}") from None
        twice = sorted({t for t in topics if topics.count(t) > 1})
        if twice:
            raise ParameterError(f"recorder_node.topics: {', '.join(twice)} named twice (after resolution)")
        data = {"recorded_by": f"afc_ros {self.get_fully_qualified_name()}", **(custom_data or {})}
        try:
            self.writer = BagWriter(bag_path(c.output), compression=c.compression, chunk_size=c.chunk_size,
                                    custom_data=data)
        except (FileExistsError, OSError) as exc:
            raise ParameterError(f"recorder_node.output: cannot create the bag: {exc}") from None
        self.health = Health(self, Status.RECORDER)
        known = {self.resolve_topic_name(name): spec for name, spec in qos.PUBLISHED.items()}
        for resolved in topics:
            if resolved in known:  # adapted to its publishers, or before them to what the package's nodes offer
                type_name, ours = known[resolved]
                self._subscribe(resolved, type_name, self._offered(resolved) or [ours])
            else:
                self._pending.append(resolved)
        if self._pending:
            self._discovery = self.create_timer(DISCOVERY_PERIOD_S, self._discover, clock=self.steady)
        if c.flush_interval > 0:
            self.create_timer(c.flush_interval, self.writer.flush, clock=self.steady)
        self.create_timer(1.0, self._diagnostics, clock=self.steady)
        self.get_logger().info(f"recording {len(c.topics)} topics into {self.writer.path}")

    def _offered(self, name: str) -> List[QoSProfile]:
        return [info.qos_profile for info in self.get_publishers_info_by_topic(name)]

    def _subscribe(self, name: str, type_name: str, offered: List[QoSProfile]) -> None:
        """Record ``name`` with a QoS every ``offered`` profile serves, which metadata.yaml keeps."""
        topic = self.writer.add_topic(name, type_name, [qos_document(q) for q in offered])
        self.counts[name] = TopicCounts()
        self.coverage[name] = cov.Coverage(cov.STAMPED if starts_with_stamp(type_name) else cov.RECEIVED)
        self._open(topic, adapted_qos(offered))

    def _open(self, topic: TopicInfo, profile: QoSProfile) -> None:
        name, counts = topic.name, self.counts[topic.name]
        reliable = profile.reliability == ReliabilityPolicy.RELIABLE
        events = SubscriptionEventCallbacks(message_lost=lambda info: self._lost(name, counts, info),
                                            incompatible_qos=lambda info: self._incompatible(name, info),
                                            matched=lambda info: counts.follow(reliable and info.current_count == 1))
        self.subscriptions_by_topic[name] = (self.create_subscription(
            message_class(topic.type), name, self._callback(topic, counts, self.coverage[name]), profile, raw=True,
            event_callbacks=events), profile)

    def _lost(self, name: str, counts: TopicCounts, info) -> None:
        """DDS says samples of ``name`` will never arrive (a publisher with a short history
        overwrote them before we acknowledged): count them and say so, never silently."""
        counts.lost += info.total_count_change
        self._error(name, f"{name}: {counts.lost} messages lost before reaching the recorder")

    def _incompatible(self, name: str, info) -> None:
        """A publisher this subscription cannot match (a best-effort /clock from a simulator or a
        bag player, against the package's reliable one).  While the subscription has matched
        nobody, nothing is in flight: it is replaced by one adapted to the publishers found,
        whose QoS metadata.yaml then records.  Beside a matched publisher a switch could lose
        or repeat its messages: the other publisher's are not recorded, and the error says so."""
        sub, current = self.subscriptions_by_topic[name]
        offered = self._offered(name)
        profile = adapted_qos(offered) if offered else None
        if sub.get_publisher_count() == 0 and profile is not None and \
                (profile.reliability, profile.durability) != (current.reliability, current.durability):
            topic = self.writer.summary.topics[name]
            self.destroy_subscription(sub)
            self._open(topic, profile)
            topic.offered_qos_profiles = [qos_document(q) for q in offered]
            self.get_logger().info(f"{name}: its publishers offer {profile.reliability.name.lower()}/"
                                   f"{profile.durability.name.lower()}: recording with that")
            return
        self._error(name, f"{name}: a publisher offers a QoS this subscription cannot match "
                          f"({info.last_policy_kind}); its messages are not recorded")

    def _error(self, topic: str, text: str) -> None:
        """Log an error at most once a second per topic (rclpy's throttle is per call site)."""
        now = time.monotonic()
        if now - self._last_error.get(topic, -1e9) >= 1.0:
            self._last_error[topic] = now
            self.get_logger().error(text)

    @property
    def lost(self) -> int:
        """Messages that did not make it into the bag: lost upstream or not written."""
        return sum(c.missing + c.received - c.written for c in self.counts.values())

    def _callback(self, topic: TopicInfo, counts: TopicCounts, coverage: cov.Coverage) -> Callable:
        clock, write, error = self.get_clock(), self.writer.write, self._error
        stamped = coverage.source == cov.STAMPED

        def store(data: bytes, publish_ns: Optional[int], now: int, seq: Optional[int] = None) -> None:
            counts.received += 1
            if counts.sequence(seq):
                error(topic.name, f"{topic.name}: {counts.gaps} messages missing from its publisher's sequence "
                                  "(never received)")
            try:
                write(topic, data, now, now if publish_ns is None else publish_ns)
            except (OSError, ValueError) as exc:  # disk full, closed bag: counted, logged, visible
                error(topic.name, f"{topic.name}: write failed: {exc}")
                return
            counts.written += 1
            try:
                coverage.add(cov.cdr_stamp_ns(data) if stamped else now)
            except (struct.error, IndexError):  # shorter than its stamp: recorded as is, not covered
                pass

        if not self._message_info:  # EventsExecutor: it takes each message itself, one per event
            return lambda data: store(data, None, clock.now().nanoseconds)
        subscriptions, name = self.subscriptions_by_topic, topic.name

        def take_queued(data: bytes, info: Mapping[str, int]) -> None:
            """The message handed over, then what else is queued (the executor's own take,
            Subscription.handle.take_message, so a batch costs one wait-set round); log_time is
            read once, after the batch was taken: every message in it had arrived by then."""
            sub = subscriptions[name][0]
            if counts.single and sub.get_publisher_count() != 1:  # a second publisher before its matched event
                counts.follow(False)
            batch = [(data, info)]
            with sub.handle:
                while len(batch) < BATCH:
                    taken = sub.handle.take_message(sub.msg_type, True)
                    if taken is None:
                        break
                    batch.append(taken)
            now = clock.now().nanoseconds
            for raw, meta in batch:
                store(raw, meta["source_timestamp"], now, meta.get("publication_sequence_number"))

        return take_queued

    def _discover(self) -> None:
        types = dict(self.get_topic_names_and_types())
        for name in list(self._pending):
            offered = self._offered(name)
            if name not in types or not offered:
                continue
            if len(types[name]) != 1:
                self.get_logger().error(f"{name}: several types on one topic ({', '.join(types[name])}): not recorded",
                                        throttle_duration_sec=5.0)
                continue
            self._pending.remove(name)
            self._subscribe(name, types[name][0], offered)
            self.get_logger().info(f"discovered {name} ({types[name][0]}): recording it")
        if not self._pending:
            self._discovery.cancel()

    def _diagnostics(self) -> None:
        lost = self.lost
        values = {topic_counter(name, "received"): c.received for name, c in self.counts.items()}
        values.update({topic_counter(name, "written"): c.written for name, c in self.counts.items()})
        values.update({topic_counter(name, "lost"): c.missing for name, c in self.counts.items()})
        values["waiting for"] = ", ".join(self._pending) or "-"
        self.health.publish(ERROR if lost else OK, f"{lost} messages lost or not written" if lost else "recording",
                            values)

    def drain(self, spin_once: Callable[..., None], quiet_s: float = 0.3, limit_s: float = 10.0) -> None:
        """Take what DDS still holds for us (a stop request must not lose queued messages):
        spin until nothing new arrived for ``quiet_s``."""
        start = last_change = time.monotonic()
        seen = -1
        while time.monotonic() - last_change < quiet_s and time.monotonic() - start < limit_s:
            total = sum(c.received for c in self.counts.values())
            if total != seen:
                seen, last_change = total, time.monotonic()
            spin_once(timeout_sec=0.05)

    def _coverage_documents(self) -> Dict[str, Dict[str, Any]]:
        """Per topic: the times covered and the counts (bag.coverage; metadata and report)."""
        return {name: {**self.coverage[name].document(), "received": c.received, "written": c.written,
                       "lost": c.missing}
                for name, c in self.counts.items()}

    def report(self) -> str:
        """One line per topic: received and written, then the times covered (bag.coverage)."""
        width = max((len(n) for n in self.counts), default=5)
        lines = [f"  {name:<{width}}  received {c.received:>8}  written {c.written:>8}"
                 + (f"  LOST {c.missing}" if c.missing else "")
                 + f"  {cov.describe(self.coverage[name].document())}" for name, c in self.counts.items()]
        lines += [f"  {name:<{width}}  never published" for name in self._pending]
        return "\n".join(lines)

    def close(self) -> Path:
        """Finalise the bag (idempotent) and log what was recorded."""
        if self._closed:
            return self.writer.path
        self._closed = True
        self.writer.custom_data["coverage"] = cov.to_json(self._coverage_documents())
        path = self.writer.close()
        total = sum(c.written for c in self.counts.values())
        if self.lost:
            self.get_logger().error(f"bag {path} closed: {total} messages, {self.lost} LOST\n{self.report()}")
        else:
            self.get_logger().info(f"bag {path} closed: {total} messages\n{self.report()}")
        return path

    def destroy_node(self) -> None:
        self.close()
        super().destroy_node()


def main(args: Optional[Sequence[str]] = None) -> None:
    """Exit status 0, 2 on a refused start, 1 when messages were lost (the bag is still finalised)."""
    made: List[RecorderNode] = []

    def make(params_files: Sequence[str]) -> RecorderNode:
        made.append(RecorderNode(message_info=True, params_files=params_files))
        return made[0]

    status = run_node(make, args, executor=SingleThreadedExecutor,
                      on_stop=lambda node, executor: node.drain(executor.spin_once),
                      schedule=lambda node: node.params.config.scheduling)
    sys.exit(status or (1 if made and made[0].lost else 0))


if __name__ == "__main__":
    main()
