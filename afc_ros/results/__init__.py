"""What a run leaves in its directory: ``metrics.json`` (report.py) and the figures (plots.py),
for the offline simulation, the ROS pipeline and the analysis of bags alike; and a recorded
run read back from its bag (analysis.py: samples, completeness, metrics).  No rclpy."""

__all__ = ["analysis", "plots", "report"]
