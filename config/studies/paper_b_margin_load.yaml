# The load margin: case (b) behind encoder_1khz, link 2 with its load heavier and heavier (the
# paper's 3 kg up to 5x) while every model keeps the nominal arm: an unknown plant for afc, a model
# error for pd and ct.  (Link 2's inertia grows with its mass.)
study:
  scenario: ../scenarios/paper_b.yaml
  params_files: [../interfaces/encoder_1khz.yaml]
  laws: [afc, pd, ct]
  duration: 20.0
  seed: 1
  runs: 1
  tracking_bound: 0.1         # rad, max |e| over the last half: pd stays within 0.06 on the ideal interface
  grid:
    load:
      1x: {plant_node.arm.me: 3.0, plant_node.arm.ie: 0.23}
      1.5x: {plant_node.arm.me: 4.5, plant_node.arm.ie: 0.345}
      2x: {plant_node.arm.me: 6.0, plant_node.arm.ie: 0.46}
      3x: {plant_node.arm.me: 9.0, plant_node.arm.ie: 0.69}
      4x: {plant_node.arm.me: 12.0, plant_node.arm.ie: 0.92}
      5x: {plant_node.arm.me: 15.0, plant_node.arm.ie: 1.15}
