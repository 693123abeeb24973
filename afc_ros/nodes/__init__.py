"""ROS 2 adapters over afc_ros.core and afc_ros.protocol: parameters in, messages in and out,
nothing clever.  The five executables (``plant_node``, ``controller_node``, ``reference_node``,
``recorder_node``, ``replay_node``), what they share, one module per idea (``health``: the log
and /diagnostics; ``graph``: what only DDS can tell; ``backpressure``; ``clocks``; ``process``:
main(), scheduling, the heap; ``qos``; ``ros_params``; ``any_publisher``; ``upstream``: rclpy's
private names), and ``pipeline``: the recorded loop in one process (afc_ros.run, tests)."""

__all__ = ["any_publisher", "backpressure", "clocks", "controller_node", "graph", "health", "pipeline", "plant_node",
           "process", "qos", "recorder_node", "reference_node", "replay_node", "ros_params", "upstream"]
