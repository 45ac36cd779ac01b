# The thesis's system with every agent a process on this host: plant (with the preset faults of
# a thesis case), estimator, navigator, monitor, planner and the four control agents. Used by
# `marc scenario` (which sets the variables) and by hand:
#   MARC_CASE=2 MARC_SEED=1 MARC_DELAY=3 MARC_RUN_DIR=/tmp/run MARC_CONTROLLER=train-out/controller.json \
#     marc launch agents
version: 1
name: agents
domain: 42
dds: cyclonedds
clock: lockstep
processes:
  - {name: plant, role: plant, args: [--case, "${MARC_CASE}", --seed, "${MARC_SEED}", --delay, "${MARC_DELAY}"]}
  - {name: estimator, role: estimator, respawn: on-failure}
  - {name: navigator, role: navigator, respawn: on-failure,
     args: [--state, "${MARC_RUN_DIR}/navigator.state"]}
  - {name: monitor, role: monitor, respawn: on-failure,
     args: [--state, "${MARC_RUN_DIR}/monitor.state"]}
  - {name: planner, role: planner, respawn: on-failure,
     args: [--memory, "${MARC_RUN_DIR}/planner.db", --controller, "${MARC_CONTROLLER}"]}
  - {name: control.1, role: control, args: [--wheel, "1"], respawn: on-failure}
  - {name: control.2, role: control, args: [--wheel, "2"], respawn: on-failure}
  - {name: control.3, role: control, args: [--wheel, "3"], respawn: on-failure}
  - {name: control.4, role: control, args: [--wheel, "4"], respawn: on-failure}
mission:
  goal: [35, 35]
  timeout: 180s
