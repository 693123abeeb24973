"""Configuration: what each node's parameters are, where they come from, what they build.

* ``spec``: how a parameter is declared (``param``, ``group``) and the rule of one value;
* ``schema``: every node's parameters, declared once, as its typed configuration;
* ``checks``: the unknown-key rule and a node's values checked against the schema;
* ``files``: ROS 2 parameter files read without ROS (scenarios, layers);
* ``build``: the core objects (plant, control law) a configuration describes;
* ``python -m afc_ros.configuration`` prints doc/parameters.md.

No rclpy import anywhere here: nodes/ros_params.py is the ROS side of the same schema.
"""

__all__ = ["build", "checks", "files", "schema", "spec"]
