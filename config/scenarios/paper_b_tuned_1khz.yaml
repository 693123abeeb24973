# Case (b) behind the encoder_1khz interface (1 kHz, 1 ms latency, velocity from 20-bit encoder differences; the
# profile's values are written in) with afc's gains tuned there, the prediction [C16] on, over latencies drawn
# from 0.5 to 2.5 ms, the disturbance's amplitude 0.5x-1.5x and position noise up to 10 µrad (doc/interfaces.md):
# Tuned by python -m afc_ros.tune config/studies/paper_b_tune_1khz.yaml (trial 55 of 120):
# worst joint's last-half RMS 0.003557 rad over its runs, max |u| 675 N m.
#   controller_node.afc.eta_f: 4.692363837084543
#   controller_node.afc.eta_g: 6.772463475654923
#   controller_node.lambda_gains: 29.53444775001683
#   controller_node.k0_gains: 2.1421524921380204
#   controller_node.afc.delay_margin: 0.34133986301108277
#   membership: 3 sets
# this file's own run (20 s): rms_error_last_half:joint1 0.001973, max_effort:joint1 609.1, rms_error_last_half:joint2 0.001171, max_effort:joint2 204.3, max_effort 609.1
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
    lambda_gains: [29.53444775001683, 29.53444775001683]
    k0_gains: [2.1421524921380204, 2.1421524921380204]
    afc:
      eps0: 0.001
      eta_f: 4.692363837084543
      eta_g: 6.772463475654923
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
      predict: true
      loop_delay: 0.002
      delay_margin: 0.34133986301108277
    fuzzy:
      centers: [-1.25, 0.0, 1.25]
      width: 0.5
    model: {m1: 2.0, me: 3.0, l1: 1.2, lc1: 0.8, lce: 0.75, i1: 0.11, ie: 0.23, de: 0.5235987755982988}
reference_node:
  ros__parameters:
    use_sim_time: true
    joint_names: [joint1, joint2]
    amplitude: [1.0, 1.0]
    omega: [1.0, 1.0]
    phase: [0.0, 0.0]
    offset: [0.0, 0.0]
