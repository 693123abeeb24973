# Tuning afc for case (b) behind the encoder_1khz interface (1 kHz, velocity from encoder
# differences) with the prediction [C16] on (paper_b.yaml's afc.predict), a margin built in: the
# trials meet latencies drawn from 0.5 to 2.5 ms (the profile's is 1 ms), the disturbance's
# amplitude from 0.5x to 1.5x and position noise up to 10 µrad, and the base scenario itself;
# the worst run's worst joint is minimised, within the paper's peak torque (1118 N m).
# `python -m afc_ros.tune config/studies/paper_b_tune_1khz.yaml --out DIR`; what it found is
# config/scenarios/paper_b_tuned_1khz.yaml (doc/interfaces.md).  With two workers the trials
# finish in no fixed order, so another run samples other trials and may find another optimum.
study:
  scenario: ../scenarios/paper_b.yaml
  params_files: [../interfaces/encoder_1khz.yaml]
  laws: [afc]
  duration: 20.0
  seed: 20261222
  runs: 4
  draws:
    plant_node.interface.latency: {uniform: [0.0005, 0.0025]}
    plant_node.disturbance.torque.amplitude: {uniform: [0.5, 1.5], relative: scale}
    plant_node.interface.position_noise: {uniform: [0.0, 1.0e-5]}
tune:
  trials: 120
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
