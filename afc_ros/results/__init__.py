"""What a run leaves in its directory: ``metrics.json`` (report.py) and the figures (plots.py),
for the offline simulation, the ROS pipeline and the analysis of bags alike.  No rclpy."""
