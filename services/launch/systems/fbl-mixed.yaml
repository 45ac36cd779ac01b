# The plant services with the Fbl baseline on both vendors at once: plant and navigator on
# Fast DDS, estimator and controller on Cyclone DDS. Lockstep.
version: 1
name: fbl-mixed
domain: 42
dds: cyclonedds
clock: lockstep
processes:
  - {name: plant, role: plant, dds: fastdds, respawn: on-failure}
  - {name: estimator, role: estimator, respawn: on-failure}
  - {name: navigator, role: navigator, dds: fastdds, respawn: on-failure}
  - {name: fbl, role: fbl, respawn: on-failure}
mission:
  goal: [35, 35]
  timeout: 120s
