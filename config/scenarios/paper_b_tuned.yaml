# Case (b) of the paper with afc's gains tuned: what `python -m afc_ros.tune config/studies/paper_b_tune.yaml
# --out DIR --trials 200` found (trial 176 of 200; doc/studies.md, "Tuning"). Everything else is paper_b.yaml,
# but afc.predict ([C16], which only acts behind a profile): these gains diverge with it behind encoder_1khz.
# Over its 5 runs (this one and 4 of the robustness study's draws): worst joint's last-half RMS 0.001114 rad, max |u| 1091 N m.
#   controller_node.afc.eta_f: 476.4530993644367
#   controller_node.afc.eta_g: 0.3267166570040714
#   controller_node.lambda_gains: 59.97541005777142
#   controller_node.k0_gains: 3.166384002090702
#   membership: 5 sets
# this file's own run (20 s): rms_error_last_half:joint1 0.0007517, max_effort:joint1 1084, rms_error_last_half:joint2 0.0002847, max_effort:joint2 389.3, max_effort 1084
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
controller_node:
  ros__parameters:
    use_sim_time: true
    joint_names: [joint1, joint2]
    controller_type: afc
    control_rate: 1000.0
    lambda_gains: [59.97541005777142, 59.97541005777142]
    k0_gains: [3.166384002090702, 3.166384002090702]
    afc:
      eps0: 0.001
      eta_f: 476.4530993644367
      eta_g: 0.3267166570040714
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
