"""rosbag2-compatible MCAP bags, without rosbag2 and without rclpy.

``writer`` writes a bag directory the way ``ros2 bag record -s mcap`` does on Jazzy,
``reader`` reads one back (raw or decoded) and recovers a bag whose recorder was killed,
``msgdef`` finds message definitions and type hashes in the installed ``share/`` trees.
``python -m afc_ros.bag info|recover BAG`` is the command-line face.
"""

__all__ = ["coverage", "frames", "metadata", "msgdef", "reader", "writer"]
