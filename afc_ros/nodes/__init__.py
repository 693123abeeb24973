"""ROS 2 adapters over afc_ros.core and afc_ros.protocol: parameters in, messages in and out,
nothing clever.  The five executables (``plant_node``, ``controller_node``, ``reference_node``,
``recorder_node``, ``replay_node``), what they share (``common``, ``qos``, ``ros_params``,
``any_publisher``), and ``pipeline``: the recorded loop in one process (afc_ros.run, tests)."""

__all__ = ["any_publisher", "common", "controller_node", "pipeline", "plant_node", "qos", "recorder_node",
           "reference_node", "replay_node", "ros_params"]
