# Case (b) of the paper (seed Figs 4-6): torque disturbance d(t) = [2 + 5 sin 2t, 1 + 2.5 sin 2t] N m
# (THEORY §7; the seed never states it), robust term on.
# A ROS 2 parameter file: the same file drives
#   ros2 run afc_ros <node> --ros-args --params-file config/scenarios/paper_b.yaml
# and the offline simulation
#   python -m afc_ros.sim config/scenarios/paper_b.yaml
# Values are THEORY §7's; every parameter and its range: doc/parameters.md.
plant_node:
  ros__parameters:
    joint_names: [joint1, joint2]
    arm: {m1: 2.0, me: 3.0, l1: 1.2, lc1: 0.8, lce: 0.75, i1: 0.11, ie: 0.23, de: 0.5235987755982988}
    initial_positions: [0.5, 0.25]
    initial_velocities: [0.0, 0.0]
    step_size: 0.001
    substeps: 10
    disturbance:
      torque: {enabled: true, bias: [2.0, 1.0], amplitude: [5.0, 2.5], omega: 2.0, phase: 0.0}

controller_node:
  ros__parameters:
    use_sim_time: true             # the plant's states are on its /clock, in both modes
    joint_names: [joint1, joint2]
    controller_type: afc
    control_rate: 1000.0
    lambda_gains: [30.0, 30.0]
    k0_gains: [5.0, 5.0]
    afc:
      eps0: 0.001
      eta_f: 0.5
      eta_g: 0.5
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
      # [C16] behind a robot interface (a profile's loop_delay), the robust term acts on the error
      # predicted at the command's action; inert on the paper's ideal interface (loop_delay 0)
      predict: true
    fuzzy:
      centers: [-1.25, 0.0, 1.25]
      width: 0.5
    # The controller's model of the arm, used only by the ct and pd baselines.
    model: {m1: 2.0, me: 3.0, l1: 1.2, lc1: 0.8, lce: 0.75, i1: 0.11, ie: 0.23, de: 0.5235987755982988}

reference_node:
  ros__parameters:
    use_sim_time: true             # the plant's states are on its /clock, in both modes
    joint_names: [joint1, joint2]
    amplitude: [1.0, 1.0]
    omega: [1.0, 1.0]
    phase: [0.0, 0.0]
    offset: [0.0, 0.0]
