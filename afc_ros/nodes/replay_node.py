"""replay_node BAG: publishes a bag's messages on their topics with the recorded timing.

What ``ros2 bag play`` does, for machines without rosbag2: messages go out in the order
they were recorded, serialized as recorded, each at ``start + (log_time - first) / rate``
of wall time; publishers offer the QoS recorded for each topic (reliability and durability
of its first offered profile).  With ``clock`` the node publishes /clock from the playhead's
recorded time at ``clock_rate`` (``ros2 bag play --clock``) and does not replay a recorded
/clock, so a bag can drive nodes running with ``use_sim_time``.  ``loop`` starts over at the
end; time then jumps back, as it does with rosbag2.

Playback runs in a thread (sleeping to each message's time), the executor serves parameters
and diagnostics; the executable exits when a non-looping playback ends.
"""

from __future__ import annotations

import fnmatch
import sys
import threading
import time
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args
from rosgraph_msgs.msg import Clock

from . import qos
from ..bag import reader
from ..configuration.schema import ReplayConfig
from ..errors import ParameterError
from ..protocol.outgoing import ns_to_stamp
from ..protocol.status import OK, Status
from .clocks import steady_clock
from .health import Health
from .process import run_node
from .qos import message_class
from .ros_params import NodeParameters

MATCH_TIMEOUT_S = 30.0
_RELIABILITY = {"reliable": ReliabilityPolicy.RELIABLE, "best_effort": ReliabilityPolicy.BEST_EFFORT}
_DURABILITY = {"transient_local": DurabilityPolicy.TRANSIENT_LOCAL, "volatile": DurabilityPolicy.VOLATILE}


REPLAY_DEPTH = 1000  # history of every replay publisher: absorbs a subscriber's hiccup at kHz rates


def recorded_qos(offered: List[Dict]) -> QoSProfile:
    """The publisher QoS for a recorded topic: reliability and durability as its first recorded
    publisher offered them; a deep history (a replay at rate > 1 outpaces the original)."""
    first = offered[0] if offered else {}
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(REPLAY_DEPTH, int(first.get("depth", 0))),
                      reliability=_RELIABILITY.get(first.get("reliability"), ReliabilityPolicy.RELIABLE),
                      durability=_DURABILITY.get(first.get("durability"), DurabilityPolicy.VOLATILE))


class ReplayNode(Node):
    def __init__(self, bag: Path, *, params_files: Sequence[str] = (), **kwargs) -> None:
        super().__init__("replay_node", **kwargs)
        self.steady = steady_clock()  # wall-clock timers (diagnostics, polling)
        self.params = NodeParameters(self, ReplayConfig, params_files)
        c = self.params.config
        self.bag = Path(bag)
        try:
            with reader.BagReader(self.bag) as bag_file:
                recorded = bag_file.topics
        except reader.BagError as exc:
            raise ParameterError(f"replay_node: {exc}") from None
        patterns = c.topics
        chosen = {name: t for name, t in recorded.items() if any(fnmatch.fnmatchcase(name, pat) for pat in patterns)}
        if c.clock:
            chosen.pop(qos.CLOCK_TOPIC, None)
        if not chosen:
            raise ParameterError(f"replay_node.topics: {list(patterns)} matches none of {sorted(recorded)}")
        self.publishers_by_topic = {
            name: self.create_publisher(message_class(t.type), name, recorded_qos(t.offered_qos_profiles))
            for name, t in chosen.items()}
        self.clock_pub = self.create_publisher(Clock, qos.CLOCK_TOPIC, qos.CLOCK) if c.clock else None
        self.published = 0
        self.loops = 0
        self.finished = threading.Event()
        self._stop = threading.Event()
        self.health = Health(self, Status.REPLAY)
        self.create_timer(1.0, self._diagnostics, clock=self.steady)
        self._thread = threading.Thread(target=self._play, name="replay", daemon=True)
        self.get_logger().info(f"playing {len(chosen)} topics of {self.bag} at rate {c.rate:g}"
                               + (" with /clock" if c.clock else ""))
        self._thread.start()

    def _wait_for_subscribers(self, wanted: int) -> None:
        self.get_logger().info(f"waiting for {wanted} subscriber(s) on every played topic")
        deadline = time.monotonic() + MATCH_TIMEOUT_S
        while not self._stop.is_set():
            short = [n for n, pub in self.publishers_by_topic.items() if pub.get_subscription_count() < wanted]
            if not short:
                return
            if time.monotonic() > deadline:
                self.get_logger().warning(f"{len(short)} topics have fewer than {wanted} subscribers after "
                                          f"{MATCH_TIMEOUT_S:g} s ({', '.join(short)}); playing anyway")
                return
            time.sleep(0.01)

    def _play(self) -> None:
        c = self.params.config
        if c.wait_for_subscribers:
            self._wait_for_subscribers(c.wait_for_subscribers)
        time.sleep(c.delay)
        try:
            while not self._stop.is_set():
                self._play_once(c)
                if not c.loop or self._stop.is_set():
                    break
                self.loops += 1
                self.get_logger().info(f"loop {self.loops}: starting over (time jumps back)")
        except Exception as exc:  # a broken bag ends playback loudly, not silently
            self.get_logger().error(f"playback stopped: {type(exc).__name__}: {exc}")
        self.get_logger().info(f"played {self.published} messages")
        self.finished.set()

    def _play_once(self, c: ReplayConfig) -> None:
        rate, offset_ns = c.rate, int(round(c.start_offset * 1e9))
        clock_period = 1.0 / c.clock_rate
        first: Optional[int] = None
        start = next_clock = 0.0
        with reader.BagReader(self.bag) as recorded:
            for m in recorded.messages(list(self.publishers_by_topic)):
                if first is None:
                    first = m.log_time_ns + offset_ns
                if m.log_time_ns < first:
                    continue  # before the start offset
                if not start:  # the schedule starts at the first message played, not before the skip
                    start = next_clock = time.monotonic()
                due = start + (m.log_time_ns - first) / 1e9 / rate
                while True:
                    now = time.monotonic()
                    if self.clock_pub is not None and now >= next_clock:
                        bag_ns = first + int((now - start) * rate * 1e9)
                        self.clock_pub.publish(Clock(clock=ns_to_stamp(min(bag_ns, m.log_time_ns))))
                        next_clock = max(next_clock + clock_period, now)  # late: no burst of /clock
                        continue
                    if now >= due or self._stop.is_set():
                        break
                    wake = min(due, next_clock) if self.clock_pub is not None else due
                    time.sleep(max(0.0, wake - now))
                if self._stop.is_set():
                    return
                self.publishers_by_topic[m.topic].publish(m.data)
                self.published += 1

    def _diagnostics(self) -> None:
        self.health.publish(OK, "finished" if self.finished.is_set() else "playing",
                            {"published": self.published, "loops": self.loops})

    def destroy_node(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)
        super().destroy_node()


def main(args: Optional[Sequence[str]] = None) -> None:
    argv = remove_ros_args(list(sys.argv if args is None else args))[1:]
    if len(argv) != 1:
        rclpy.logging.get_logger("replay_node").fatal("usage: replay_node BAG [--ros-args -p rate:=2.0 ...]")
        sys.exit(2)
    holder: List[ReplayNode] = []

    def make(params_files: Sequence[str]) -> ReplayNode:
        holder.append(ReplayNode(Path(argv[0]), params_files=params_files))
        return holder[0]

    sys.exit(run_node(make, args, until=lambda: bool(holder) and holder[0].finished.is_set()))


if __name__ == "__main__":
    main()
