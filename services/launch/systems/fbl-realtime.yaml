# The plant services with the Fbl baseline, realtime (10 ms steps), all on Fast DDS.
version: 1
name: fbl-realtime
domain: 42
dds: fastdds
clock: realtime
processes:
  - {name: plant, role: plant, respawn: on-failure}
  - {name: estimator, role: estimator, respawn: on-failure}
  - {name: navigator, role: navigator, respawn: on-failure}
  - {name: fbl, role: fbl, respawn: on-failure}
mission:
  goal: [35, 35]
  timeout: 60s
