# The ideal interface (the paper's, and every scenario's without a profile): the controller sees
# the exact state of the very instant its command starts to act, at the scenario's rate, and the
# actuators deliver any torque step at once.  Read over a scenario like any profile:
#   python -m afc_ros.sim config/scenarios/paper_b.yaml --params-file config/interfaces/ideal.yaml
plant_node:
  ros__parameters:
    interface:
      enabled: false

controller_node:
  ros__parameters:
    # no delay for [C15] to allow for, nothing for [C16] to predict (over a scenario that was
    # written behind another profile, e.g. paper_b_tuned_1khz, the paper's law exactly)
    afc:
      loop_delay: 0.0
