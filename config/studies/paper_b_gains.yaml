# afc's gains on the paper's case (b): a grid over the adaptation rate eta_f, Lambda and the
# membership sets, each run as the paper's 20 s; the report's map is eta_f x Lambda, one panel per
# membership set.  `python -m afc_ros.study config/studies/paper_b_gains.yaml --out DIR`
study:
  scenario: ../scenarios/paper_b.yaml
  laws: [afc]
  duration: 20.0
  seed: 1
  runs: 1                     # the paper's conditions exactly (no draws)
  grid:
    controller_node.afc.eta_f: [0.5, 10.0, 50.0, 100.0, 200.0, 300.0]
    controller_node.lambda_gains: [[20.0, 20.0], [30.0, 30.0], [40.0, 40.0]]
    membership:
      3 sets: {controller_node.fuzzy.centers: [-1.25, 0.0, 1.25], controller_node.fuzzy.width: 0.5}
      5 sets: {controller_node.fuzzy.centers: [-1.5, -0.75, 0.0, 0.75, 1.5], controller_node.fuzzy.width: 0.4}
  map: [controller_node.afc.eta_f, controller_node.lambda_gains]
