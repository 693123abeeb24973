"""The paper's set-up: plant_node, controller_node and reference_node, optionally recorded.

    ros2 launch afc_ros afc.launch.py                                   # paper_b, lockstep
    ros2 launch afc_ros afc.launch.py scenario:=paper_a mode:=realtime  # wall-clock pace, with limits
    ros2 launch afc_ros afc.launch.py record:=true bag:=runs/my_bag     # a complete bag from t = 0
    ros2 launch afc_ros afc.launch.py scenario:=panda interface:=franka  # behind a robot's interface

Each loop node reads the scenario file, then config/interfaces/<interface>.yaml (interface:=,
doc/interfaces.md), then config/realtime.yaml (mode:=realtime), then config/record.yaml
(record:=true: the loop waits until recorder_node subscribes), exactly the files of the
README's ros2 run commands.  controller_node configures and activates itself
(autostart); ``ros2 lifecycle set /controller_node deactivate`` stops its commands.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

PACKAGE = "afc_ros"
LOOP_NODES = ("plant_node", "controller_node", "reference_node")
RECORDER = "recorder_node"
SCENARIOS = ("paper_a", "paper_b", "paper_b_harsh", "paper_b_tuned", "paper_b_tuned_1khz", "planar3", "ur5", "panda",
             "so101")
INTERFACES = ("ideal", "encoder_1khz", "encoder_500hz", "franka", "ur_direct_torque")  # config/interfaces/
MODES = {"lockstep": (), "realtime": ("realtime.yaml",)}  # overlays, read after the scenario
RECORD_OVERLAY = "record.yaml"


def _nodes(context):
    config = os.path.join(get_package_share_directory(PACKAGE), "config")
    scenario = LaunchConfiguration("scenario").perform(context)
    record = LaunchConfiguration("record").perform(context).lower() == "true"
    files = [os.path.join(config, "scenarios", scenario + ".yaml"),
             os.path.join(config, "interfaces", LaunchConfiguration("interface").perform(context) + ".yaml")]
    files += [os.path.join(config, f) for f in MODES[LaunchConfiguration("mode").perform(context)]]
    if record:
        files.append(os.path.join(config, RECORD_OVERLAY))
    nodes = [Node(package=PACKAGE, executable=name, name=name, parameters=files, output="screen", emulate_tty=True)
             for name in LOOP_NODES]
    if record:
        nodes.insert(0, Node(package=PACKAGE, executable=RECORDER, name=RECORDER, output="screen",
                             parameters=[{"output": ParameterValue(LaunchConfiguration("bag"), value_type=str),
                                          "use_sim_time": True}]))
    return nodes


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value="paper_b", choices=list(SCENARIOS),
                              description="config/scenarios/<scenario>.yaml"),
        DeclareLaunchArgument("interface", default_value="ideal", choices=list(INTERFACES),
                              description="config/interfaces/<interface>.yaml: the robot interface profile"),
        DeclareLaunchArgument("mode", default_value="lockstep", choices=list(MODES),
                              description="lockstep (deterministic, = offline) or realtime (config/realtime.yaml)"),
        DeclareLaunchArgument("record", default_value="false", choices=["true", "false"],
                              description="record every topic with recorder_node (config/record.yaml)"),
        DeclareLaunchArgument("bag", default_value="rosbag2_{stamp}", description="recorder_node's output"),
        OpaqueFunction(function=_nodes),
    ])
