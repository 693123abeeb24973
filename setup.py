"""ament_python package afc_ros: `colcon build` on a ROS 2 install, or `pip install` into a venv.

ROS itself (rclpy and the message packages) is deliberately not in install_requires: on a
ROS install it comes from the distribution, and a pip copy would shadow it.  Without a ROS
install, requirements/ros-jazzy.txt pins the ROS 2 Jazzy wheels from PyPI.
"""

from glob import glob

from setuptools import find_packages, setup

package_name = "afc_ros"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/config/scenarios", glob("config/scenarios/*.yaml")),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
        ("share/" + package_name, ["LICENSE"]),
    ],
    install_requires=["setuptools", "numpy", "numba", "scipy", "pyyaml", "matplotlib", "mcap", "mcap-ros2-support",
                      "zstandard", "lz4"],
    extras_require={"test": ["pytest"]},
    zip_safe=True,
    maintainer="afc_ros developers",
    maintainer_email="dev@afc-ros.local",
    description="Robust adaptive fuzzy control of a two-link manipulator, as ROS 2 nodes",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "plant_node = afc_ros.nodes.plant_node:main",
            "controller_node = afc_ros.nodes.controller_node:main",
            "reference_node = afc_ros.nodes.reference_node:main",
            "recorder_node = afc_ros.nodes.recorder_node:main",
            "replay_node = afc_ros.nodes.replay_node:main",
        ]
    },
)
