# Can a gain set tuned behind encoder_1khz beat computed torque on both joints there, with a
# latency margin, within the paper's peak torque?  The experiment behind doc/interfaces.md's
# answer (no, by 1 % on joint 1 at best); the shipped tuned set is paper_b_tune_1khz.yaml's.
# Case (b) behind the encoder_1khz interface with the prediction [C16] on.  A trial's value is
# its own run (the scenario behind the profile, 1 ms) scored against ct's on that run (ct with
# paper_b's own gains, 1.90e-3 / 9.23e-3 rad): the largest ratio of a joint's last-half RMS to
# ct's, below 1 beating it on both joints.  The draws only constrain: every one must track (max
# |e| over its last half within 0.05 rad) and none diverge, at latencies drawn from 1.5 to
# 2.2 ms (1.6 to 2.1 ms in these six draws), the disturbance's amplitude from 0.5x to 1.5x and
# position noise up to 10 µrad; no run above the paper's peak torque (1118 N m; ct's is 524).
# Found here (2026-12-22, 160 trials, ~8 min on 2 workers): trial 31, 1.92e-3 / 9.7e-4 rad at
# 1 ms (1.01x / 0.11x ct's), 930 N m; it diverges at 2.5 ms of latency (tracks at 2 and at 3-4).
# Without the torque limit, sets far below ct on both joints that track every draw exist, at
# 6000-14000 N m of peak: trial 2 (K0 16) 7.3e-4 / 8.4e-4 rad, tracking to 3 ms, takes 6464 N m
# on the first tick (the scenario's initial error) and under 100 N m after 1 s.
#   python -m afc_ros.tune config/studies/paper_b_tune_1khz_ct.yaml --out DIR
study:
  scenario: ../scenarios/paper_b.yaml
  params_files: [../interfaces/encoder_1khz.yaml]
  laws: [afc]
  duration: 20.0
  seed: 20261222
  runs: 6
  draws:
    plant_node.interface.latency: {uniform: [0.0015, 0.0022]}
    plant_node.disturbance.torque.amplitude: {uniform: [0.5, 1.5], relative: scale}
    plant_node.interface.position_noise: {uniform: [0.0, 1.0e-5]}
tune:
  trials: 160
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
  objective: {runs: nominal, relative_to: ct, torque_penalty: 1.0e-5}   # per N m of the peak
  constraints: {max_effort: 1118.0, tracked: true}
  # the first trial: paper_b_tuned_1khz.yaml's set (tuned with the worst draw as the value: 4 %
  # above ct on joint 1 at 1 ms, tracking to 5 ms), a feasible point for the search to go on from
  start:
    - controller_node.afc.eta_f: 4.692363837084543
      controller_node.afc.eta_g: 6.772463475654923
      controller_node.lambda_gains: 29.53444775001683
      controller_node.k0_gains: 2.1421524921380204
      controller_node.afc.delay_margin: 0.34133986301108277
      membership: 3 sets
