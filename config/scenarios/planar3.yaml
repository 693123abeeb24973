# A planar three-link arm from its URDF (config/urdf/planar3.urdf): the paper's law on three joints,
# with the paper's full grid of rules (3 Gaussian sets on each of the 6 inputs: 3^6 = 729 rules).
# Case (b)'s kind of conditions: a torque disturbance on every joint, and a 1 kg load picked up at
# the tool at t = 10 s.  The baselines (pd, ct) take the URDF as their model, 20 % light
# (model_mass_scale 0.8), and never know the load.
# A ROS 2 parameter file, as the paper's scenarios:
#   python -m afc_ros.sim config/scenarios/planar3.yaml --controller all
#   ros2 run afc_ros <node> --ros-args --params-file config/scenarios/planar3.yaml
# The /** section reaches every node that declares its parameters (the arm: plant and controller).
/**:
  ros__parameters:
    joint_names: [joint1, joint2, joint3]
    urdf_file: package://afc_ros/config/urdf/planar3.urdf

plant_node:
  ros__parameters:
    initial_positions: [0.5, 0.25, 0.0]
    initial_velocities: [0.0, 0.0, 0.0]
    effort_limit: [0.0, 0.0, 0.0]   # the URDF's: 200 N m
    step_size: 0.001
    substeps: 4                     # RK4 at 0.25 ms: Pinocchio's ABA four times per sub-step
    disturbance:
      torque: {enabled: true, bias: [2.0, 1.0, 0.2], amplitude: [5.0, 2.5, 0.5], omega: 2.0, phase: 0.0}
      payload: {enabled: true, time: 10.0, mass: 1.0, inertia: 0.001, frame: tool}

controller_node:
  ros__parameters:
    use_sim_time: true
    controller_type: afc
    control_rate: 1000.0
    lambda_gains: [30.0, 30.0, 30.0]
    k0_gains: [5.0, 5.0, 5.0]
    effort_limit: [0.0, 0.0, 0.0]
    model_mass_scale: 0.8
    afc:
      eps0: 0.001
      eta_f: 50.0                   # the paper's 0.5 learns too slowly for this arm (issue 21 tunes)
      eta_g: 5.0
      eta_delta: 0.001
      xi_f_bar: [0.2, 0.2, 0.2]
      xi_g_bar: [0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2]
      sigma0: 0.1                   # 1 / max over q of lambda_max(M(q)) = 0.104 for this arm
      delta0: 0.01
      delta_min: 0.001
      delta_floor: true
      g0: 5.0                       # G(x) = M(x)^-1 of this arm is 1-25: from g0 = 1 the law starts 25 times
                                    # too bold on the light joint 3 and chatters at the effort limit
      g_min: 0.05
      projection: true
      robust: true
    fuzzy:
      centers: [-1.25, 0.0, 1.25]
      width: 0.5

reference_node:
  ros__parameters:
    use_sim_time: true
    amplitude: [0.8, 0.6, 0.5]
    omega: [1.0, 1.0, 1.0]
    phase: [0.0, 0.5, 1.0]
    offset: [0.0, 0.0, 0.0]
