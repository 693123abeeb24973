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

reference_node:
  ros__parameters:
    sample_period: 0.002
