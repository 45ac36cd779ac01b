# marc QoS profiles: one vendor-neutral file, read by marc::bus and applied identically to
# Fast DDS and Cyclone DDS (a test reads back what each vendor's entities got).
# Durations: 250ms, 2s, 100us, infinite. Profiles may start from an earlier one with `base:`.
version: 1

# Participant transport and discovery (both vendors). Defaults suit one host on loopback;
# docs/deployment.md shows the settings for several hosts.
participant:
  interface: lo              # pin one interface (override: --iface or MARC_IFACE)
  multicast: false           # lo has no multicast: unicast discovery to the peers below
  peers: [127.0.0.1]
  lease_duration: 3s         # participant lease (vendor defaults 20 s / 10 s are too slow)
  announcement_period: 500ms
  heartbeat_period: 100ms    # reliable writers (Fast DDS default 3 s delays late joiners)
  max_participants_per_host: 48
  receive_buffer: 1MiB       # UDP socket receive buffer (Fast DDS keeps the OS's 208 KiB otherwise)
  # No shared memory on either vendor: Fast DDS SHM files survive SIGKILL and break later runs.

profiles:
  # High-rate sensor/estimate/reference/command streams. Deadline 3 periods of 10 ms: a
  # silent producer is reported within 30 ms.
  stream:
    reliability: best_effort
    durability: volatile
    history: keep_last
    depth: 4
    deadline: 30ms
  # The streams the monitor analyses in windows of 64 steps (tick, estimate, reference): their
  # writers also keep the last 256 steps (four windows), reliably. A reader that asks for this
  # profile (the monitor: service::topic_qos) gets every step repaired under loss and, when it
  # (re)starts, the 256 steps written before it matched: a monitor killed at any step of a window
  # and back within 192 steps (1.92 s: a fourth restart's 800 ms back-off and a slow start) still
  # has every step of that window. Every other reader
  # asks `stream` (best effort, the newest sample, no wait for a repair: the topics' `reader:`).
  # max_blocking_time: a writer never waits long for a slow reliable reader (KEEP_LAST
  # replaces the oldest sample; Cyclone throttles a writer whose unacknowledged bytes pile up).
  stream_kept:
    base: stream
    reliability: reliable
    max_blocking_time: 1ms
    durability: transient_local
    depth: 256
    durability_service_depth: 256
  # Same streams in lockstep runs: nothing may be lost, the plant waits for all four commands.
  stream_reliable:
    base: stream
    reliability: reliable
    max_blocking_time: 50ms
    depth: 16
  # Wheel commands with hot standby: the strongest live writer of each wheel wins.
  stream_exclusive:
    base: stream
    ownership: exclusive
    ownership_strength: 100
    liveliness: automatic
    liveliness_lease: 35ms    # a dead owner's wheel passes to its hot standby within ~50 ms
  # The current value of something, for late joiners and restarted agents: one per key.
  state_durable:
    reliability: reliable
    max_blocking_time: 100ms
    durability: transient_local
    history: keep_last
    depth: 1
    durability_service_depth: 1
  # The readers of the fault vectors: the writer keeps the current one (state_durable: a late
  # joiner gets the last window only), a reader keeps 8, so that a burst is not cut to its last:
  # a monitor back from an outage publishes the windows that ended meanwhile at once, and a
  # reader 1 deep (the planner's) kept only the newest of them. The goal's readers too: a
  # participant that floods the goal topic (its samples refused by the writer check: docs/bus.md)
  # overwrote the mission's one goal in a reader 1 deep before the navigator took it.
  state_burst:
    base: state_durable
    depth: 8
  # Keyed memories (controller memory M_s): every key's latest value survives for late joiners.
  state_memory:
    base: state_durable
    depth: 1
    max_instances: 1024
  # The planner's outputs of state (system config, active controller, controller memory):
  # EXCLUSIVE ownership, so with a hot standby planner every reader — a late joiner too — takes
  # the strongest live planner's samples only (the standby's older ones never override them).
  state_owned:
    base: state_durable
    ownership: exclusive
    ownership_strength: 100
    liveliness: manual_by_topic   # asserted by marc::bus (see status_liveliness)
    liveliness_lease: 200ms
    liveliness_assert: 25ms
  memory_owned:
    base: state_memory
    ownership: exclusive
    ownership_strength: 100
    liveliness: manual_by_topic   # asserted by marc::bus (see status_liveliness)
    liveliness_lease: 200ms
    liveliness_assert: 25ms
  # Commands and results: nothing lost, a late joiner still sees the recent ones.
  events:
    reliability: reliable
    max_blocking_time: 200ms
    durability: transient_local
    history: keep_last
    depth: 64
    durability_service_depth: 64
  # Agent status: durable state that also carries liveliness: a dead agent is noticed within
  # the lease (the planner's failure detector).
  # manual_by_topic, asserted by marc::bus every 25 ms (8 chances per lease under loss): Fast
  # DDS 2.9 keeps an AUTOMATIC writer of a killed process alive while any other participant
  # asserts its own (eProsima/Fast-DDS#4373): the planner saw a killed agent only at the 3 s
  # participant lease (docs/qos.md).
  status_liveliness:
    base: state_durable
    liveliness: manual_by_topic
    liveliness_lease: 200ms
    liveliness_assert: 25ms
  # Big learned state (monitor snapshot).
  snapshot:
    base: state_durable
    max_blocking_time: 500ms

# DDS Security's governance by topic class (marc/bus/roles.hpp: stream = the 100 Hz data,
# command = orders, configuration, controllers, goals, injections): none | sign | encrypt.
# `marc security create` signs it into the keystore (its options override it); a plain system
# does not read it. Streams: encrypt measured 0.67x (Cyclone) / 0.46x (Fast DDS) the plain
# lockstep steps/s; sign is refused with Fast DDS (2.9.1 cannot decode SIGNed samples):
# docs/security.md.
security:
  discovery: encrypt         # discovery and liveliness
  commands: encrypt
  streams: encrypt

topics:
  marc/sensors/encoder: stream
  marc/sensors/gps: stream
  marc/sensors/ins: stream
  marc/sim/ground_truth: stream
  marc/sim/tick: {writer: stream_kept, reader: stream}
  marc/estimation/state: {writer: stream_kept, reader: stream}
  marc/estimation/reference: {writer: stream_kept, reader: stream}
  marc/control/wheel_command: stream_exclusive
  marc/control/controller: memory_owned
  marc/control/learned: events
  marc/control/active: state_owned
  marc/agents/command: events
  marc/agents/status: status_liveliness
  marc/monitor/fault_vector: {writer: state_durable, reader: state_burst}
  marc/monitor/snapshot: snapshot
  marc/mission/goal: {writer: state_durable, reader: state_burst}
  marc/mission/system_config: state_owned
  marc/mission/fault_injection: events
  marc/mission/fault_result: events
