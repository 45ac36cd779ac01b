# As agents.yaml, with the vendors mixed: plant, estimator, control.1/2 on Fast DDS, the rest on Cyclone DDS.
# a thesis case), estimator, navigator, monitor, planner and the four control agents. Used by
# `marc scenario` (which sets the arguments) and by hand (`--show-args` lists them):
#   marc launch agents-mixed --set MARC_CASE=2 --set MARC_RUN_DIR=/tmp/run --set MARC_CONTROLLER=train-out/controller.json
version: 1
name: agents-mixed
domain: 42
dds: cyclonedds   # planner, monitor and control.3/4 below; the rest on Fast DDS
clock: lockstep
processes:
  - {name: plant, role: plant, dds: fastdds, args: [--case, "${MARC_CASE}", --seed, "${MARC_SEED}", --delay, "${MARC_DELAY}"]}
  - {name: estimator, role: estimator, dds: fastdds, respawn: on-failure}
  - {name: navigator, role: navigator, respawn: on-failure,
     args: [--state, "${MARC_RUN_DIR}/navigator.state"]}
  - {name: monitor, role: monitor, respawn: on-failure,
     args: [--state, "${MARC_RUN_DIR}/monitor.state"]}
  - {name: planner, role: planner, respawn: on-failure,
     args: [--memory, "${MARC_RUN_DIR}/planner.db", --controller, "${MARC_CONTROLLER}"]}
  - {name: control.1, role: control, dds: fastdds, args: [--wheel, "1"], respawn: on-failure}
  - {name: control.2, role: control, dds: fastdds, args: [--wheel, "2"], respawn: on-failure}
  - {name: control.3, role: control, args: [--wheel, "3"], respawn: on-failure}
  - {name: control.4, role: control, args: [--wheel, "4"], respawn: on-failure}
args:
  MARC_CASE: {default: "1", help: "thesis case: 1 2 3a 3b-flfr 3b-flrr 3c 4, or a named fault (marc_fault_sweep --list)"}
  MARC_SEED: {default: "1", help: "the plant's seed (sensor noise, fault times)"}
  MARC_DELAY: {default: "3", help: "case 4: the actuator delay in periods"}
  MARC_RUN_DIR: {help: "directory of the agents' state (planner memory, monitor and navigator state)"}
  MARC_CONTROLLER: {help: "the controller file of `marc train` the planner starts with"}
mission:
  goal: [35, 35]
  timeout: 180s
