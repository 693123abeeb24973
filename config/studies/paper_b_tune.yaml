# Tuning afc for the paper's case (b): `python -m afc_ros.tune config/studies/paper_b_tune.yaml --out DIR`.
# A trial is judged on the paper's run itself (nominal) and on 4 draws of the robustness study's
# conditions; it must not diverge nor command more than the paper's own peak torque (1118 N m over
# the paper's 20 s run).  What it found is config/scenarios/paper_b_tuned.yaml (doc/studies.md).
study:
  scenario: ../scenarios/paper_b.yaml
  laws: [afc]
  duration: 20.0
  seed: 20261218              # the robustness study's seed: its first 4 draws
  runs: 4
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
tune:
  trials: 40
  seed: 0
  nominal: true
  space:
    controller_node.afc.eta_f: {loguniform: [1.0, 500.0]}
    controller_node.afc.eta_g: {loguniform: [0.05, 20.0]}
    controller_node.lambda_gains: {uniform: [15.0, 60.0]}
    controller_node.k0_gains: {uniform: [2.0, 20.0]}
    membership:
      choice:
        3 sets: {controller_node.fuzzy.centers: [-1.25, 0.0, 1.25], controller_node.fuzzy.width: 0.5}
        5 sets: {controller_node.fuzzy.centers: [-1.5, -0.75, 0.0, 0.75, 1.5], controller_node.fuzzy.width: 0.4}
  objective: {torque_penalty: 1.0e-7}   # rad per N m of the largest max |u|: 1000 N m weigh 1e-4 rad
  constraints: {max_effort: 1118.0}
