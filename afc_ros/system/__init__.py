"""What the package needs from the machine and the installation, without rclpy: the
process's real-time scheduling (``scheduling``), the package's files on an install or a
checkout (``share``), and Fast DDS's settings for every node's process (``dds``, its
``fastdds_profiles.xml`` beside it).
"""

__all__ = ["dds", "scheduling", "share"]
