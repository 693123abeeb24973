# Case (b) plus the other disturbances the paper names (afc.predict, [C16], left off: its
# behaviour behind a profile is [C15]'s alone): viscous + Coulomb friction, seeded random
# torque noise, and a payload change on link 2 at t = 10 s (3 kg -> 4 kg, inertia 0.23 -> 0.3 kg m^2).
# A ROS 2 parameter file: the same file drives
#   ros2 run afc_ros <node> --ros-args --params-file config/scenarios/paper_b_harsh.yaml
# and the offline simulation
#   python -m afc_ros.sim config/scenarios/paper_b_harsh.yaml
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
      friction: {enabled: true, viscous: [0.5, 0.5], coulomb: [0.3, 0.3], smoothing: 0.01}
      noise: {enabled: true, std: [0.5, 0.5], sample_period: 0.01, seed: 1}
      payload: {enabled: true, time: 10.0, mass: 4.0, inertia: 0.3}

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
