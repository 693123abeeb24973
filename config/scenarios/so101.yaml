# The SO-101 (LeRobot's small hobby arm) from its URDF (example-robot-data), gravity on: its five
# arm joints; the sixth servo, the gripper's jaw, is held closed (held_joints).  Links of 0.1 kg,
# inertias down to 4e-5 kg m^2 at the wrist roll: the other end of the scale from the UR5.  Every
# joint tracks q_d,i = q0_i + 0.3 sin(t + i) about q0 = (0, -0.8, 0.8, 0.5, 0) rad, inside the
# limits; at t = 10 s the gripper picks up 100 g.  Every model-based part knows the arm 20 % light
# (model_mass_scale 0.8) and never knows the load.  afc: the rule base linear in the joints
# (residual.*: 5 x 9 rules), doc/theory.md §8.  The URDF's effort limit is 10 N m per servo.
#   python -m afc_ros.sim config/scenarios/so101.yaml --controller all
/**:
  ros__parameters:
    joint_names: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll]
    urdf_file: package://example-robot-data/robots/so_arm_description/urdf/so101.urdf
    held_joints: "gripper=0.0"

plant_node:
  ros__parameters:
    initial_positions: [0.0, -0.547559, 1.072789, 0.542336, -0.227041]   # q_d(0)
    initial_velocities: [0.0, 0.0, 0.0, 0.0, 0.0]
    effort_limit: [0.0]      # the URDF's: 10 N m
    step_size: 0.001
    substeps: 1                                   # RK4 at 1 ms (doc/decisions/0077)
    disturbance:
      payload: {enabled: true, time: 10.0, mass: 0.1, inertia: 0.00001, frame: gripper_frame_link}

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
      payload_rating: 0.2        # [R9] LeRobot publishes none: twice the 100 g load [kg]
      eta: 200.0
      eta_rho: 5.0
      rho0: 0.0
      boundary: 0.02
      position_center: [0.0, -0.8, 0.8, 0.5, 0.0]   # q0: the memberships cover the work range
      position_span: [0.5]
      velocity_span: [0.5]
    fuzzy:
      centers: [-1.25, 0.0, 1.25]
      width: 0.5

reference_node:
  ros__parameters:
    use_sim_time: true
    amplitude: [0.3, 0.3, 0.3, 0.3, 0.3]
    omega: [1.0, 1.0, 1.0, 1.0, 1.0]
    phase: [0.0, 1.0, 2.0, 3.0, -2.283185307179586]   # i rad
    offset: [0.0, -0.8, 0.8, 0.5, 0.0]
