# Every law of case (b) behind each robot interface profile, over the robustness study's draws
# (torque noise, a payload picked up, the disturbance's amplitude and frequency, the model-based
# laws' model mass): how often each tracks where.  `--runs 100` for a quick look.
study:
  scenario: ../scenarios/paper_b.yaml
  laws: [afc, pd, ct]
  duration: 20.0
  seed: 20261218
  runs: 300
  tracking_bound: 0.05
  set:                        # as paper_b_robustness.yaml
    plant_node.disturbance.noise.enabled: true
    plant_node.disturbance.noise.std: [0.5, 0.5]
    plant_node.disturbance.payload.enabled: true
  grid:
    interface:
      ideal: ../interfaces/ideal.yaml
      encoder_1khz: ../interfaces/encoder_1khz.yaml
      encoder_500hz: ../interfaces/encoder_500hz.yaml
  draws:                      # paper_b_robustness.yaml's, in its order: its draw d is this file's draw d
    plant_node.disturbance.payload.mass: {uniform: [3.0, 4.5]}
    plant_node.disturbance.payload.inertia: {uniform: [0.23, 0.35]}
    plant_node.disturbance.payload.time: {uniform: [2.0, 18.0]}
    plant_node.disturbance.torque.amplitude: {uniform: [0.5, 1.5], relative: scale}
    plant_node.disturbance.torque.omega: {uniform: [0.5, 1.5], relative: scale}
    controller_node.model_mass_scale: {uniform: [0.8, 1.2]}
    plant_node.disturbance.noise.seed: {integers: [0, 2147483647]}
