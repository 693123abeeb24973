"""ROS 2 adapters over afc_ros.core: parameters in, messages in and out, nothing clever."""
