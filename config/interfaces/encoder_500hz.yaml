# The generic interface of encoder_1khz.yaml at 500 Hz (a UR's cycle): the controller runs every
# 2 ms, the command holds for the cycle and acts 1 ms after the state's sample.  The plant's step
# is the robot's cycle; 4 RK4 sub-steps keep the integration at 0.5 ms.
plant_node:
  ros__parameters:
    step_size: 0.002
    substeps: 4
    interface:
      enabled: true
      name: encoder_500hz
      position_resolution: 5.992112452678286e-06   # 2 pi / 2^20 rad
      velocity: difference
      latency: 0.001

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
