"""A subscription that hears every publisher of a topic, whatever QoS it offers.

The controller asks for the reference reliable and transient-local, so that it receives the
reference node's latched horizon when it starts late.  An ordinary publisher (``ros2 topic
pub``, a planner, most nodes' defaults) offers volatile durability, which DDS does not match
with a transient-local request: nothing would arrive, and only a QoS warning would say so.
Here, when DDS reports such a publisher (an incompatible-QoS event), a second subscription
is made with that policy relaxed (durability: volatile; reliability: best effort), once per
profile, and the log names it.  A publisher compatible with both subscriptions is heard
twice (each message is delivered to each); the controller's reference buffer takes the
same samples twice without effect.  The callback is told whether the message follows the
latched publishers' conventions (absolute stamps): always through the preferred
subscription, and through a relaxed one while a publisher matches the preferred one too,
since such a publisher's messages arrive through both and a copy must read the same.
"""

from __future__ import annotations

from typing import Any, Callable, Dict, Tuple

from rclpy.event_handler import QoSRequestedIncompatibleQoSInfo, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSPolicyKind, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription

Callback = Callable[[Any, bool], None]  # (message, latched: a latched publisher's conventions apply)


class AnyPublisherSubscription:
    def __init__(self, node: Node, msg_type: Any, topic: str, callback: Callback, preferred: QoSProfile) -> None:
        self._node, self._type, self._topic, self._callback = node, msg_type, topic, callback
        self.subscriptions: Dict[Tuple[int, int], Subscription] = {}
        self._preferred = self._subscribe(preferred, lambda: True)

    @property
    def topic_name(self) -> str:
        return next(iter(self.subscriptions.values())).topic_name

    def _subscribe(self, profile: QoSProfile, latched: Callable[[], bool]) -> Subscription:
        sub = self.subscriptions[(profile.reliability, profile.durability)] = self._node.create_subscription(
            self._type, self._topic, lambda msg: self._callback(msg, latched()), profile,
            event_callbacks=SubscriptionEventCallbacks(incompatible_qos=lambda e: self._relax(profile, e)))
        return sub

    def _relax(self, profile: QoSProfile, event: QoSRequestedIncompatibleQoSInfo) -> None:
        """A publisher this profile cannot match: subscribe with the policy it named relaxed."""
        kind = QoSPolicyKind(int(event.last_policy_kind))
        relaxed = QoSProfile(history=profile.history, depth=profile.depth, reliability=profile.reliability,
                             durability=profile.durability)
        if kind == QoSPolicyKind.DURABILITY:
            relaxed.durability = DurabilityPolicy.VOLATILE
        elif kind == QoSPolicyKind.RELIABILITY:
            relaxed.reliability = ReliabilityPolicy.BEST_EFFORT
        else:
            self._node.get_logger().warning(f"a publisher on {self.topic_name} offers an incompatible "
                                            f"{kind.name.lower()} policy: it is not heard")
            return
        if (relaxed.reliability, relaxed.durability) in self.subscriptions:
            return
        self._subscribe(relaxed, lambda: self._preferred.get_publisher_count() > 0)
        self._node.get_logger().info(
            f"a publisher on {self.topic_name} offers {kind.name.lower()} incompatible with "
            f"{profile.reliability.name.lower()}/{profile.durability.name.lower()}: also subscribed "
            f"{relaxed.reliability.name.lower()}/{relaxed.durability.name.lower()}")

    def destroy(self) -> None:
        for sub in self.subscriptions.values():
            self._node.destroy_subscription(sub)
