# Tuning afc for case (b) behind the encoder_1khz interface (1 kHz, velocity from encoder
# differences), with a margin built in: besides the profile's own 1 ms the trials meet latencies
# drawn up to 3 ms and position noise up to 30 µrad, on the robustness study's conditions.
# `python -m afc_ros.tune config/studies/paper_b_tune_1khz.yaml --out DIR`; what it found is
# config/scenarios/paper_b_tuned_1khz.yaml (doc/interfaces.md).
study:
  scenario: ../scenarios/paper_b.yaml
  params_files: [../interfaces/encoder_1khz.yaml]
  laws: [afc]
  duration: 20.0
  seed: 20261218              # the robustness study's seed
  runs: 6
  set:
    plant_node.disturbance.noise.enabled: true
    plant_node.disturbance.noise.std: [0.5, 0.5]
    plant_node.disturbance.payload.enabled: true
  draws:
    plant_node.disturbance.payload.mass: {uniform: [3.0, 4.5]}
    plant_node.disturbance.payload.inertia: {uniform: [0.23, 0.35]}
    plant_node.disturbance.payload.time: {uniform: [2.0, 18.0]}
    plant_node.disturbance.torque.amplitude: {uniform: [0.5, 1.5], relative: scale}
    plant_node.disturbance.torque.omega: {uniform: [0.5, 1.5], relative: scale}
    controller_node.model_mass_scale: {uniform: [0.8, 1.2]}
    plant_node.disturbance.noise.seed: {integers: [0, 2147483647]}
    plant_node.interface.latency: {uniform: [0.0005, 0.003]}
    plant_node.interface.position_noise: {uniform: [0.0, 3.0e-5]}
tune:
  trials: 40
  seed: 0
  nominal: true
  space:
    controller_node.afc.eta_f: {loguniform: [1.0, 500.0]}
    controller_node.afc.eta_g: {loguniform: [0.05, 20.0]}
    controller_node.lambda_gains: {uniform: [15.0, 60.0]}
    controller_node.k0_gains: {uniform: [2.0, 20.0]}
    controller_node.afc.delay_margin: {uniform: [0.3, 0.8]}
    membership:
      choice:
        3 sets: {controller_node.fuzzy.centers: [-1.25, 0.0, 1.25], controller_node.fuzzy.width: 0.5}
        5 sets: {controller_node.fuzzy.centers: [-1.5, -0.75, 0.0, 0.75, 1.5], controller_node.fuzzy.width: 0.4}
  objective: {torque_penalty: 1.0e-7}
  constraints: {max_effort: 1118.0}
