# Franka (FR3 / Panda) through the FCI (libfranka, franka_ros2), doc/interfaces.md for the sources:
# - 1 kHz; the command answering a state acts at the next cycle (1 ms);
# - dq is the derivative of the measured positions (noisy; franka_ros2 leaves libfranka's low-pass
#   off, franka_ros2#126): the backward difference of 20-bit positions;
# - the torque rate is limited to kMaxTorqueRate = 1000 N m/s (libfranka's rate_limiting.h): the robot
#   refuses faster steps, so the law commands within the limit itself (interface.torque_rate_limit in /**);
# - the robot compensates gravity itself: the command is on top of it (the controller's laws leave
#   gravity out: interface.gravity_compensation reaches both nodes);
# - 20 consecutive missed commands end in the reflex communication_constraints_violation (Panda;
#   the FR3 tolerates none).
# The effort limits (87 N m joints 1-4, 12 N m joints 5-7) are the Panda URDF's <limit effort>.
/**:
  ros__parameters:
    interface.gravity_compensation: true
    interface.torque_rate_limit: [1000.0]   # the robot's limiter and the law's, which then does not adapt on
                                             # the change it could not make

plant_node:
  ros__parameters:
    interface:
      enabled: true
      name: franka
      position_resolution: 5.992112452678286e-06   # 2 pi / 2^20 rad
      velocity: difference
      latency: 0.001
      watchdog_cycles: 20
      watchdog_reason: communication_constraints_violation

controller_node:
  ros__parameters:
    # [C15] the delay the robust term allows for: 1 ms latency + 0.5 ms (the command held over the
    # 1 ms cycle) + 0.5 ms (a backward difference is the velocity of half a cycle ago)
    afc:
      loop_delay: 0.002
