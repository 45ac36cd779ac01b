# The plant services with the Fbl baseline, lockstep, all on Cyclone DDS: case 1 to (35 m, 35 m).
version: 1
name: fbl-lockstep
domain: 42
dds: cyclonedds
clock: lockstep
processes:
  - {name: plant, role: plant, respawn: on-failure}
  - {name: estimator, role: estimator, respawn: on-failure}
  - {name: navigator, role: navigator, respawn: on-failure}
  - {name: fbl, role: fbl, respawn: on-failure}
mission:
  goal: [35, 35]
  tolerance: 0.25
  timeout: 120s
