# Recording a run of separate processes completely, from t = 0: each loop node waits until
# recorder_node subscribes to the topics it publishes, matched, before its first message there.
# Discovery between processes can take seconds (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), and
# the states and commands are volatile: without this a recorder matched late misses the start.
#   ros2 run afc_ros recorder_node --ros-args -p output:=my_bag -p use_sim_time:=true
#   ros2 run afc_ros plant_node --ros-args --params-file config/scenarios/paper_b.yaml --params-file config/record.yaml
#   ... controller_node and reference_node the same way
# Read over a scenario (and config/realtime.yaml). A loop started this way waits for the
# recorder, and says so every 5 s.
plant_node:
  ros__parameters:
    wait_for_node: recorder_node   # on /joint_states and /clock

controller_node:
  ros__parameters:
    wait_for_node: recorder_node   # on the commands and ~/state

reference_node:
  ros__parameters:
    wait_for_node: recorder_node   # on /reference
