# The delay margin: case (b) behind the encoder_1khz profile (1 kHz, velocity from encoder
# differences; each law as that profile configures it, afc's loop_delay 2 ms), the latency
# swept past the profile's 1 ms to failure.  The report's Margins table says, per law, the last
# latency at which it tracked.  `python -m afc_ros.study config/studies/paper_b_margin_latency.yaml --out DIR`
study:
  scenario: ../scenarios/paper_b.yaml
  params_files: [../interfaces/encoder_1khz.yaml]
  laws: [afc, pd, ct]
  duration: 20.0
  seed: 1
  runs: 1                     # the nominal case; more draws need a draws: section
  tracking_bound: 0.1         # rad, max |e| over the last half: pd stays within 0.06 on the ideal interface
  grid:
    plant_node.interface.latency: [0.0, 0.0005, 0.001, 0.0015, 0.002, 0.003, 0.004, 0.006, 0.008, 0.012, 0.016, 0.024]
