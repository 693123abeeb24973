# Universal Robots e-Series direct torque control (PolyScope >= 5.23.0, the client library's
# direct_torque_control example; doc/interfaces.md for the sources):
# - 500 Hz (2 ms); the command answering a state acts 1 ms after its sample (half a cycle);
# - the commanded torque is added to the robot's own gravity compensation, and to its friction
#   compensation (scale 0.8 of the arm's friction, ur_msgs FrictionModelParameters' order);
# - the external control program stops when no command came for its RobotReceiveTimeout, 20 ms
#   by default (10 cycles).
# The plant steps at the robot's cycle, 4 RK4 sub-steps (0.5 ms).
/**:
  ros__parameters:
    interface.gravity_compensation: true

plant_node:
  ros__parameters:
    step_size: 0.002
    substeps: 4
    interface:
      enabled: true
      name: ur_direct_torque
      position_resolution: 5.992112452678286e-06   # 2 pi / 2^20 rad
      velocity: difference
      latency: 0.001
      friction_compensation: 0.8
      watchdog_cycles: 10
      watchdog_reason: "RobotReceiveTimeout (20 ms): the external control program stopped"

controller_node:
  ros__parameters:
    control_rate: 500.0
    # [C15] the delay the robust term allows for: 1 ms latency + 1 ms (the command held over the
    # 2 ms cycle) + 1 ms (a backward difference is the velocity of half a cycle ago)
    afc:
      loop_delay: 0.003

reference_node:
  ros__parameters:
    sample_period: 0.002
