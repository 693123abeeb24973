# Case (b) behind the encoder_1khz interface (1 kHz, 1 ms latency, velocity from 20-bit encoder differences; the
# profile's values are written in) with afc's gains tuned there over latencies drawn up to 3 ms and position noise
# up to 30 µrad (doc/interfaces.md):
# Tuned by python -m afc_ros.tune config/studies/paper_b_tune_1khz.yaml (trial 157 of 160):
# worst joint's last-half RMS 0.006628 rad over its runs, max |u| 726 N m.
#   controller_node.afc.eta_f: 480.0952961295339
#   controller_node.afc.eta_g: 0.1525935432523491
#   controller_node.lambda_gains: 43.595239705639734
#   controller_node.k0_gains: 4.663844964090069
#   controller_node.afc.delay_margin: 0.42822132259694456
#   membership: 5 sets
# this file's own run (20 s): rms_error_last_half:joint1 0.004349, max_effort:joint1 642, rms_error_last_half:joint2 0.001445, max_effort:joint2 230.9, max_effort 642
plant_node:
  ros__parameters:
    joint_names: [joint1, joint2]
    arm: {m1: 2.0, me: 3.0, l1: 1.2, lc1: 0.8, lce: 0.75, i1: 0.11, ie: 0.23, de: 0.5235987755982988}
    initial_positions: [0.5, 0.25]
    initial_velocities: [0.0, 0.0]
    step_size: 0.001
    substeps: 10
    disturbance:
      torque:
        enabled: true
        bias: [2.0, 1.0]
        amplitude: [5.0, 2.5]
        omega: 2.0
        phase: 0.0
    interface: {enabled: true, name: encoder_1khz, position_resolution: 5.992112452678286e-06,
      velocity: difference, latency: 0.001}
controller_node:
  ros__parameters:
    use_sim_time: true
    joint_names: [joint1, joint2]
    controller_type: afc
    control_rate: 1000.0
    lambda_gains: [43.595239705639734, 43.595239705639734]
    k0_gains: [4.663844964090069, 4.663844964090069]
    afc:
      eps0: 0.001
      eta_f: 480.0952961295339
      eta_g: 0.1525935432523491
      eta_delta: 0.001
      xi_f_bar: [0.2, 0.2]
      xi_g_bar: [0.2, 0.2, 0.2, 0.2]
      sigma0: 0.068
      delta0: 0.01
      delta_min: 0.001
      delta_floor: true
      g0: 1.0
      g_min: 0.05
      projection: true
      robust: true
      loop_delay: 0.002
      delay_margin: 0.42822132259694456
    fuzzy:
      centers: [-1.5, -0.75, 0.0, 0.75, 1.5]
      width: 0.4
    model: {m1: 2.0, me: 3.0, l1: 1.2, lc1: 0.8, lce: 0.75, i1: 0.11, ie: 0.23, de: 0.5235987755982988}
reference_node:
  ros__parameters:
    use_sim_time: true
    joint_names: [joint1, joint2]
    amplitude: [1.0, 1.0]
    omega: [1.0, 1.0]
    phase: [0.0, 0.0]
    offset: [0.0, 0.0]
