# The model-error margin: case (b) behind encoder_1khz, the model-based laws' model lighter and
# lighter than the arm (model_mass_scale: 1 = exact); afc's full grid uses no model, so this axis
# moves only pd and ct: its arm grows heavier instead in paper_b_margin_load.yaml.
study:
  scenario: ../scenarios/paper_b.yaml
  params_files: [../interfaces/encoder_1khz.yaml]
  laws: [afc, pd, ct]
  duration: 20.0
  seed: 1
  runs: 1
  tracking_bound: 0.1         # rad, max |e| over the last half: pd stays within 0.06 on the ideal interface
  grid:
    controller_node.model_mass_scale: [1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2]
