# A Franka Panda (7 arm joints) from its URDF (example-robot-data), gravity on, its two fingers
# held at 3 cm (held_joints: Pinocchio's reduced model; they are not controlled).  Every arm joint
# tracks q_d,i = q0_i + 0.3 sin(t + i) about q0 = (0, -0.6, 0, -2.0, 0, 1.8, 0.8) rad, inside the
# joint limits and away from singularities: joint 2 stays below -0.3 rad, off q2 = 0, where joints 1
# and 3 are coaxial and their difference moves only links 1-2 (0.03 kg m^2 against joint 1's 1.1;
# the per-joint gains of afc and pd there excite it until a joint passes its speed limit, within
# 13-60 s; doc/urdf_arms.md); at t = 10 s the hand picks up 2 kg.  The URDF's joint
# damping acts on the plant (its <dynamics damping>); every model-based part knows the arm 20 %
# light (model_mass_scale 0.8) and knows neither the load nor the damping.  afc runs the rule base
# linear in the joints (residual.*: 7 x 9 rules), doc/theory.md §8.
#   python -m afc_ros.sim config/scenarios/panda.yaml --controller all
/**:
  ros__parameters:
    joint_names: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
    urdf_file: package://example-robot-data/robots/panda_description/urdf/panda.urdf
    held_joints: "panda_finger_joint1=0.03, panda_finger_joint2=0.03"

plant_node:
  ros__parameters:
    initial_positions: [0.0, -0.347559, 0.272789, -1.957664, -0.227041, 1.512323, 0.716175]   # q_d(0)
    initial_velocities: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    effort_limit: [0.0]   # the URDF's: 87 N m (joints 1-4), 12 (5-7)
    step_size: 0.001
    substeps: 1                                          # RK4 at 1 ms (doc/decisions/0077)
    disturbance:
      payload: {enabled: true, time: 10.0, mass: 2.0, inertia: 0.001, frame: panda_hand_tcp}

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
      payload_rating: 3.0        # [R9] the Panda's datasheet payload [kg]: the gain and rates cover it
      eta: 200.0
      eta_rho: 5.0
      rho0: 0.0
      boundary: 0.02
      position_center: [0.0, -0.6, 0.0, -2.0, 0.0, 1.8, 0.8]   # q0: the memberships cover the work range
      position_span: [0.5]
      velocity_span: [0.5]
    fuzzy:
      centers: [-1.25, 0.0, 1.25]
      width: 0.5

reference_node:
  ros__parameters:
    use_sim_time: true
    amplitude: [0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]
    omega: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    phase: [0.0, 1.0, 2.0, 3.0, -2.283185307179586, -1.283185307179586, -0.28318530717958623]   # i rad
    offset: [0.0, -0.6, 0.0, -2.0, 0.0, 1.8, 0.8]
