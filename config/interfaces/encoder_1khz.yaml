# A generic 1 kHz torque interface as most arms give one (doc/theory.md §9, doc/interfaces.md):
# the command answering a state acts one cycle (1 ms) after that state's sample, positions come
# from a 20-bit encoder (2^20 counts per revolution), and the velocity is the backward difference
# of the measured positions, unfiltered.  Nothing compensated by the robot, no rate limit.
#   python -m afc_ros.sim config/scenarios/paper_b.yaml --params-file config/interfaces/encoder_1khz.yaml
plant_node:
  ros__parameters:
    interface:
      enabled: true
      name: encoder_1khz
      position_resolution: 5.992112452678286e-06   # 2 pi / 2^20 rad
      velocity: difference
      latency: 0.001

controller_node:
  ros__parameters:
    # [C15] the delay the robust term allows for: 1 ms latency + 0.5 ms (the command held over the
    # 1 ms cycle) + 0.5 ms (a backward difference is the velocity of half a cycle ago)
    afc:
      loop_delay: 0.002
