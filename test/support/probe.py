"""A test's own node, watching nodes that run in other processes."""

from __future__ import annotations

from typing import Callable, Union

from support.waiting import PROGRESS_TIMEOUT, spin_until


class RosProbe:
    """A test's own node on a given DDS domain, in its own context and EventsExecutor (the
    node under test runs in other processes); subclasses add their subscriptions.
    ``message_info``: a SingleThreadedExecutor instead, the one that gives a callback taking
    two arguments the MessageInfo (the writer's publication sequence number): rclpy 7.1's
    EventsExecutor does not."""

    def __init__(self, domain_id: int, name: str, *, message_info: bool = False) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        from afc_ros.nodes.upstream import events_executor

        self._rclpy = rclpy
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.executor = (SingleThreadedExecutor if message_info else events_executor)(context=self.ctx)
        self.executor.add_node(self.node)

    def wait(self, done: Callable[[], bool], what: Union[str, Callable[[], str]],
             timeout: float = PROGRESS_TIMEOUT) -> None:
        """Spin until ``done()``; fail naming ``what`` after ``timeout`` wall seconds."""
        spin_until(lambda: self.executor.spin_once(timeout_sec=0.05), done, what, timeout)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.ctx)
