# Robustness of the UR5 scenario: afc against pd and ct over the same draws of the conditions the
# arm meets, run by `python -m afc_ros.study config/studies/ur5_robustness.yaml --out DIR` (each run
# one call of the URDF arms' whole-loop kernel).  334 draws x 3 laws = 1 002 runs of 20 s.
study:
  scenario: ../scenarios/ur5.yaml
  laws: [afc, pd, ct]
  duration: 20.0
  seed: 20261222
  runs: 334
  tracking_bound: 0.05        # rad: a run tracked if max |e| over its last half stays below, every joint
  set:                        # in every run: torque noise and a payload at the tool, their values drawn below
    plant_node.disturbance.noise.enabled: true
    plant_node.disturbance.noise.std: [0.2, 0.2, 0.2, 0.2, 0.2, 0.2]
    plant_node.disturbance.payload.enabled: true
  draws:
    # the payload at tool0: up to half the UR5's rated 5 kg, picked up at a random time
    plant_node.disturbance.payload.mass: {uniform: [0.5, 2.5]}
    plant_node.disturbance.payload.time: {uniform: [2.0, 18.0]}
    # the model error of every model-based part (pd, ct, afc's nominal model): masses and inertias ±20 %
    controller_node.model_mass_scale: {uniform: [0.8, 1.2]}
    # the noise's seed
    plant_node.disturbance.noise.seed: {integers: [0, 2147483647]}
