# The noise margin: case (b) behind encoder_1khz (velocity = the backward difference of the
# measured positions, so a position noise sigma gives a velocity noise of sqrt(2) sigma / 1 ms),
# the position noise swept from the encoder's count alone to failure.
study:
  scenario: ../scenarios/paper_b.yaml
  params_files: [../interfaces/encoder_1khz.yaml]
  laws: [afc, pd, ct]
  duration: 20.0
  seed: 1
  runs: 1
  tracking_bound: 0.1         # rad, max |e| over the last half: pd stays within 0.06 on the ideal interface
  grid:
    plant_node.interface.position_noise: [0.0, 1.0e-6, 3.0e-6, 1.0e-5, 3.0e-5, 1.0e-4, 3.0e-4, 1.0e-3]
