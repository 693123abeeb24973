# The rate margin: case (b) behind encoder_1khz's sensing and latency, the robot's cycle (the
# controller's rate, the plant's step and the reference's samples alike) slowed to failure; the
# integration stays at 0.1 ms.  afc keeps the profile's loop_delay (2 ms): the margin of the law as
# configured for 1 kHz.
study:
  scenario: ../scenarios/paper_b.yaml
  params_files: [../interfaces/encoder_1khz.yaml]
  laws: [afc, pd, ct]
  duration: 20.0
  seed: 1
  runs: 1
  tracking_bound: 0.1         # rad, max |e| over the last half: pd stays within 0.06 on the ideal interface
  grid:
    rate:
      1000 Hz: {plant_node.step_size: 0.001, plant_node.substeps: 10, controller_node.control_rate: 1000.0,
                reference_node.sample_period: 0.001}
      500 Hz: {plant_node.step_size: 0.002, plant_node.substeps: 20, controller_node.control_rate: 500.0,
               reference_node.sample_period: 0.002}
      250 Hz: {plant_node.step_size: 0.004, plant_node.substeps: 40, controller_node.control_rate: 250.0,
               reference_node.sample_period: 0.004}
      200 Hz: {plant_node.step_size: 0.005, plant_node.substeps: 50, controller_node.control_rate: 200.0,
               reference_node.sample_period: 0.005}
      125 Hz: {plant_node.step_size: 0.008, plant_node.substeps: 80, controller_node.control_rate: 125.0,
               reference_node.sample_period: 0.008}
      100 Hz: {plant_node.step_size: 0.01, plant_node.substeps: 100, controller_node.control_rate: 100.0,
               reference_node.sample_period: 0.01}
      50 Hz: {plant_node.step_size: 0.02, plant_node.substeps: 200, controller_node.control_rate: 50.0,
              reference_node.sample_period: 0.02}
