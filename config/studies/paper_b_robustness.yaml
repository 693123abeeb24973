# Robustness of the paper's case (b): afc against pd and ct over the same draws of the conditions
# the arm meets, run by `python -m afc_ros.study config/studies/paper_b_robustness.yaml --out DIR`.
# 3334 draws x 3 laws = 10 002 runs of 20 s (doc/studies.md: the file's keys, what a run is).
study:
  scenario: ../scenarios/paper_b.yaml
  laws: [afc, pd, ct]
  duration: 20.0
  seed: 20261218
  runs: 3334
  tracking_bound: 0.05        # rad: a run tracked if max |e| over its last half stays below, every joint
  set:                        # in every run: torque noise and a payload, their values drawn below
    plant_node.disturbance.noise.enabled: true
    plant_node.disturbance.noise.std: [0.5, 0.5]
    plant_node.disturbance.payload.enabled: true
  draws:
    # the payload: link 2 with its load, from the nominal 3 kg up to +50 %, picked up at a random time
    plant_node.disturbance.payload.mass: {uniform: [3.0, 4.5]}
    plant_node.disturbance.payload.inertia: {uniform: [0.23, 0.35]}
    plant_node.disturbance.payload.time: {uniform: [2.0, 18.0]}
    # the disturbance d(t) = bias + amplitude sin(omega t): amplitude and frequency ±50 %
    plant_node.disturbance.torque.amplitude: {uniform: [0.5, 1.5], relative: scale}
    plant_node.disturbance.torque.omega: {uniform: [0.5, 1.5], relative: scale}
    # the model error of pd and ct: their model's masses and inertias ±20 %
    controller_node.model_mass_scale: {uniform: [0.8, 1.2]}
    # the noise's seed
    plant_node.disturbance.noise.seed: {integers: [0, 2147483647]}
