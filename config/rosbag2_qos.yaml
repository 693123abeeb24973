# QoS overrides for recording the loop with rosbag2 instead of recorder_node (doc/ros_interfaces.md,
# "Back-pressure"):
#   ros2 bag record -s mcap -o my_bag --use-sim-time --qos-profile-overrides-path config/rosbag2_qos.yaml \
#       /joint_states /reference /effort_controller/commands /controller_node/state /clock /diagnostics
# rosbag2 subscribes with a history of 10 by default; at 1 kHz a moment of lag would overwrite samples in
# its own queue, which no DDS event reports.  KEEP_ALL keeps them until rosbag2 takes them.
/joint_states:
  history: keep_all
  reliability: reliable
  durability: volatile
/effort_controller/commands:
  history: keep_all
  reliability: reliable
  durability: volatile
/controller_node/state:
  history: keep_all
  reliability: reliable
  durability: volatile
/clock:
  history: keep_all
  reliability: reliable
  durability: volatile
/reference:
  history: keep_all
  reliability: reliable
  durability: transient_local
