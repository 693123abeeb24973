# A UR5 (6 joints) from its URDF (example-robot-data: pip install example-robot-data, or the
# URDF of your own ur_description), gravity on.  Every joint tracks q_d,i = q0_i + 0.3 sin(t + i)
# about q0 = (0, -1.2, 1.5, -1.8, -1.57, 0) rad, a pose away from the arm's singularities; at
# t = 10 s the tool picks up 2 kg.  Every model-based part knows the arm 20 % light
# (model_mass_scale 0.8) and never knows the load: pd (PD + gravity), ct (computed torque) and
# afc's nominal model alike.  afc runs the rule base linear in the joints (residual.*: 6 x 9 rules;
# the paper's full grid would be 3^12 = 531 441), doc/theory.md §8.
#   python -m afc_ros.sim config/scenarios/ur5.yaml --controller all
/**:
  ros__parameters:
    joint_names: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint,
                  wrist_3_joint]
    urdf_file: package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf

plant_node:
  ros__parameters:
    initial_positions: [0.0, -0.947559, 1.772789, -1.757664, -1.797041, -0.287677]   # q_d(0)
    initial_velocities: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    effort_limit: [0.0]      # the URDF's: 150 N m (base, shoulder, elbow), 28 (wrist)
    step_size: 0.001
    substeps: 1                                         # RK4 at 1 ms (doc/decisions/0077)
    disturbance:
      payload: {enabled: true, time: 10.0, mass: 2.0, inertia: 0.001, frame: tool0}

controller_node:
  ros__parameters:
    use_sim_time: true
    controller_type: afc
    control_rate: 1000.0
    lambda_gains: [30.0]         # one value: every joint (rates, 1/s: K and the rates are per unit of
    k0_gains: [5.0]              # each joint's design inertia, doc/theory.md [R2], [R9]: nothing per arm)
    effort_limit: [0.0]
    model_mass_scale: 0.8
    residual:
      enabled: true
      payload_rating: 5.0        # [R9] the UR5's datasheet payload [kg]: the gain and rates cover it
      eta: 200.0
      eta_rho: 5.0
      rho0: 0.0
      boundary: 0.02
      position_center: [0.0, -1.2, 1.5, -1.8, -1.57, 0.0]   # q0: the memberships cover the work range
      position_span: [0.5]
      velocity_span: [0.5]
    fuzzy:
      centers: [-1.25, 0.0, 1.25]                      # the paper's sets, on each joint's normalised inputs
      width: 0.5

reference_node:
  ros__parameters:
    use_sim_time: true
    amplitude: [0.3, 0.3, 0.3, 0.3, 0.3, 0.3]
    omega: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    phase: [0.0, 1.0, 2.0, 3.0, -2.283185307179586, -1.283185307179586]   # i rad, as an angle in [-pi, pi]
    offset: [0.0, -1.2, 1.5, -1.8, -1.57, 0.0]
