# Integration tests: processes over DDS on loopback, each test on its own domain id
# (tests/integration/domains.hpp) so ctest can run them in parallel.
add_executable(marc_bus_peer peer.cpp)
target_link_libraries(marc_bus_peer PRIVATE marc::bus marc::warnings)
target_include_directories(marc_bus_peer PRIVATE ${PROJECT_SOURCE_DIR}/tests)

marc_add_gtest(marc_integration_bus LABEL integration TIMEOUT 90
  SOURCES bus_interop_test.cpp bus_qos_readback_test.cpp bus_semantics_test.cpp
  LIBS marc::bus)
target_include_directories(marc_integration_bus PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(marc_integration_bus marc_bus_peer)

# The plant services closing the loop over DDS (4 processes per system).
# THIRD (one ctest slot, a third of a core: cmake/MarcTesting.cmake): the tests of realtime
# plants, 0.04-0.27 of a core measured (docs/development.md). PlantTick.Carries… counts what
# the best-effort streams lose on the way, a load-dependent figure: alone (in the first clean
# clone under -j6 it started beside the trainer's fixture and lost 9.6 % of its samples, bound
# 5 %; alone and in four -j6 runs before, within the bound).
marc_add_gtest(marc_integration_plant LABEL integration TIMEOUT 180
  SERIAL PlantTick.CarriesTheReadingsOfItsStepsSensorSamples
  THIRD MarcInject.* PlantLockstep.StepsOnAfterTheTimeoutAndRecoversWhenTheControllerIsBack
  SOURCES plant_loop_test.cpp
  LIBS marc::service marc::plant)
target_include_directories(marc_integration_plant PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(marc_integration_plant marc marc_svc_plant marc_svc_estimator marc_svc_navigator marc_svc_fbl)

# marc launch: the supervisor with shipped systems.
marc_add_gtest(marc_integration_launch LABEL integration TIMEOUT 180
  THIRD Launch.AKilledChildIsRestartedAndTheMissionStillEndsWell Launch.AGoalAcknowledgedButTakenByNoNavigatorFails
        Launch.*Stall*
  SOURCES launch_test.cpp
  LIBS marc::bus)
target_include_directories(marc_integration_launch PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(marc_integration_launch marc marc_svc_plant marc_svc_estimator marc_svc_navigator marc_svc_fbl)

# The agents as processes: thesis cases through `marc scenario` (9 processes per run).
marc_add_gtest(marc_integration_agents LABEL integration TIMEOUT 600
  PROPERTIES FIXTURES_REQUIRED marc_trained
  SOURCES agents_test.cpp
  LIBS marc::train marc::brains)
target_include_directories(marc_integration_agents PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(marc_integration_agents marc marc_svc_plant marc_svc_estimator marc_svc_navigator
                 marc_svc_planner marc_svc_monitor marc_svc_control)

# Fault tolerance: SIGKILL of processes, restart with state (issue 6, first pieces).
# The realtime missions take one slot on Cyclone DDS (0.13-0.32 of a core measured), two on
# Fast DDS and with a planner standby (0.53-0.72); the lockstep ones three.
marc_add_gtest(marc_integration_fault_tolerance LABEL integration TIMEOUT 300
  PROPERTIES FIXTURES_REQUIRED marc_trained
  THIRD FaultTolerance.SigkillOfAFastDdsProcessLeavesNoSharedMemory
        FaultTolerance.ThePlannerKilledMidMissionComesBackWithItsMemory
        FaultTolerance.ThePlannerNoticesKilledAgentsThroughLivelinessAndCarriesOn
        FaultTolerance.AStarvedPlannerThatSeesEveryLeaseExpireAtOnceDoesNotShutDown
        FaultTolerance.AHotStandbyTakesOverTheWheelOfAKilledControlAgent
        FaultTolerance.BothAgentsOfASideKilledWithAHotStandbyOnOneIsNoSideWithoutTorque
        FaultTolerance.TheEstimatorKilledMidMissionRejoinsFromTheNextFix
  TWO_THIRDS FaultTolerance.OnFastDdsAKilledAgentIsNoticedWithinItsLeaseInAWholeSystem
             FaultTolerance.OnFastDdsAHotStandbyTakesOverTheWheelOfAKilledControlAgent
             FaultTolerance.AHotStandbyPlannerTakesOverWithTheLatchedExclusionAndHandsBack
  SOURCES fault_tolerance_test.cpp
  LIBS marc::train marc::service)
target_include_directories(marc_integration_fault_tolerance PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(marc_integration_fault_tolerance PRIVATE
  MARC_SYSTEMS_DIR="${PROJECT_SOURCE_DIR}/services/launch/systems")
add_dependencies(marc_integration_fault_tolerance marc marc_bus_peer marc_svc_plant marc_svc_estimator
                 marc_svc_navigator marc_svc_planner marc_svc_monitor marc_svc_control)

# marc record | bag info | play against lockstep missions on both vendors (issue 7); the Node
# check runs `npm ci` of tests/tools/mcap_node into the build dir (registry or warm cache).
# Record.RecordsOnFastDdsToo runs alone: beside another lockstep mission its Fast DDS recorder
# lost 25 % of the steps in 3 of 10 runs (the kernel dropped its datagrams, RcvbufErrors), alone
# 0 of 8 (2026-12-24).
marc_add_gtest(marc_integration_record LABEL integration TIMEOUT 600
  SERIAL Record.RecordsOnFastDdsToo
  THIRD RecordLockstep.PlayRepublishesTheRecordingIntoAFreshDomain
  TWO_THIRDS RecordLockstep.TopicInfoShowsEachEndpointsQosAndThatTheyMatch Record.KilledWithSigkillTheFinishedChunksStayReadable
  SOURCES record_test.cpp
  LIBS marc::record marc::types)
target_include_directories(marc_integration_record PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(marc_integration_record PRIVATE
  MARC_NODE_SRC="${PROJECT_SOURCE_DIR}/tests/tools/mcap_node"
  MARC_NODE_WORK="${CMAKE_CURRENT_BINARY_DIR}/mcap_node")
add_dependencies(marc_integration_record marc marc_svc_plant marc_svc_estimator marc_svc_navigator marc_svc_fbl)

# marc bridge (issue 22): a live case-2 run through the Foxglove WebSocket protocol's own client
# (@foxglove/ws-protocol, tests/tools/mcap_node/bridge_client.mjs) against its recording, and
# client publishing. Its own node_modules: beside Record.* under ctest -j, no shared `npm ci`.
marc_add_gtest(marc_integration_bridge LABEL integration TIMEOUT 400
  PROPERTIES FIXTURES_REQUIRED marc_trained
  THIRD Bridge.AClientPublishesAGoalOnlyWithAllowPublishAndWhatDoesNotValidateIsRefused
  TWO_THIRDS Bridge.MalformedSilentAndStalledClientsAreCountedAndDroppedAndDoNotDisturbTheMission
             Bridge.AFoxgloveClientWatchesACase2RunLiveWithTheRecordedBytesBesideAClientThatVanishes
  SOURCES bridge_test.cpp
  LIBS marc::record marc::types marc::train)
target_include_directories(marc_integration_bridge PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(marc_integration_bridge PRIVATE
  MARC_NODE_SRC="${PROJECT_SOURCE_DIR}/tests/tools/mcap_node"
  MARC_NODE_WORK="${CMAKE_CURRENT_BINARY_DIR}/bridge_node")
add_dependencies(marc_integration_bridge marc marc_bus_peer marc_svc_plant marc_svc_estimator marc_svc_navigator
                 marc_svc_planner marc_svc_monitor marc_svc_control)

# marc chaos (issue 6): the short seeded variant in CI; the soak label runs 20 seeds.
foreach(variant integration soak)
  if(variant STREQUAL "integration")
    set(_t marc_integration_chaos)
    set(_defs MARC_CHAOS_DOMAIN=85 MARC_CHAOS_NET_DOMAIN=86 MARC_CHAOS_EXCL_DOMAIN=77 MARC_CHAOS_DEFAULT_SEEDS=1)
    set(_timeout 300)
  else()
    set(_t marc_soak_chaos)
    set(_defs MARC_CHAOS_DOMAIN=87 MARC_CHAOS_NET_DOMAIN=88 MARC_CHAOS_EXCL_DOMAIN=76 MARC_CHAOS_DEFAULT_SEEDS=20 MARC_CHAOS_SUITE=ChaosSoak
        MARC_CHAOS_SOAK=1)
    set(_timeout 3600)
  endif()
  marc_add_gtest(${_t} LABEL ${variant} TIMEOUT ${_timeout}
  PROPERTIES FIXTURES_REQUIRED marc_trained
    # (LossDelayAndAPartition… keeps three slots: its hub forwards every frame in user space, and
    # when a neighbour starved it under ctest -j6 every lease of the system expired at once.)
    THIRD *.EveryRoleKilledOnceAndTheMissionStillReachesItsGoal
    SOURCES chaos_test.cpp
    LIBS marc::train)
  target_include_directories(${_t} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${_t} PRIVATE ${_defs})
  add_dependencies(${_t} marc marc_svc_plant marc_svc_estimator marc_svc_navigator marc_svc_planner
                   marc_svc_monitor marc_svc_control)
endforeach()

# Several hosts as network namespaces (issue 6): needs root and iproute2.
marc_add_gtest(marc_integration_multihost LABEL integration TIMEOUT 300
  PROPERTIES FIXTURES_REQUIRED marc_trained
  TWO_THIRDS MultiHost.APlannerStandbyOnAnotherHostTakesOverWithTheLatchedExclusionAndHandsBack
  SOURCES multihost_test.cpp
  LIBS marc::train marc::brains)
target_include_directories(marc_integration_multihost PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(marc_integration_multihost PRIVATE
  MARC_NETNS_SH="${PROJECT_SOURCE_DIR}/tests/support/netns.sh"
  MARC_QOS_FILE="${PROJECT_SOURCE_DIR}/qos/marc.qos.yaml"
  MARC_SYSTEMS_DIR="${PROJECT_SOURCE_DIR}/services/launch/systems")
add_dependencies(marc_integration_multihost marc marc_svc_plant marc_svc_estimator marc_svc_navigator marc_svc_fbl
                 marc_svc_planner marc_svc_monitor marc_svc_control)

# Recordings against the live system: a case-2 run replayed into a fresh monitor gives the
# recorded fault vectors; a starved recorder counts what it lost (domains 140..142, 145..147).
marc_add_gtest(marc_integration_replay LABEL integration TIMEOUT 600
  PROPERTIES FIXTURES_REQUIRED marc_trained
  SOURCES replay_test.cpp
  LIBS marc::record marc::types marc::train)
target_include_directories(marc_integration_replay PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(marc_integration_replay PRIVATE MARC_QOS_FILE="${PROJECT_SOURCE_DIR}/qos/marc.qos.yaml")
add_dependencies(marc_integration_replay marc marc_bus_peer marc_svc_plant marc_svc_estimator marc_svc_navigator
                 marc_svc_planner marc_svc_monitor marc_svc_control)

# scripts/capture: a Fast DDS and a Cyclone peer on the wire, seen by tshark's RTPS dissector
# (domains 143..144; skipped without tshark or root).
marc_add_gtest(marc_integration_capture LABEL integration TIMEOUT 120
  THIRD Capture.SeesDataOfBothVendorsOnTheWire
  SOURCES capture_test.cpp)
target_include_directories(marc_integration_capture PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(marc_integration_capture PRIVATE
  MARC_CAPTURE_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/capture")
add_dependencies(marc_integration_capture marc_bus_peer)

# install() and cpack -G DEB (issue 21): a scratch prefix and an extracted package run.
# One at a time (both write the build tree's install_manifest.txt).
marc_add_gtest(marc_integration_install LABEL integration TIMEOUT 900
  PROPERTIES RESOURCE_LOCK marc_install
  SOURCES install_test.cpp)
target_include_directories(marc_integration_install PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(marc_integration_install PRIVATE
  MARC_CMAKE="${CMAKE_COMMAND}" MARC_CPACK="${CMAKE_CPACK_COMMAND}" MARC_BUILD_DIR="${CMAKE_BINARY_DIR}"
  MARC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(marc_integration_install marc marc_svc_plant marc_svc_estimator marc_svc_navigator marc_svc_fbl
                 marc_svc_planner marc_svc_monitor marc_svc_control)

# DDS Security (issue 20): secure missions on both vendors and mixed, rogue participants beside
# (each in its own process: Cyclone DDS 0.10 crashed with plain and secure participants of
# different identities on one domain in one process).
add_executable(marc_security_rogue rogue.cpp)
target_link_libraries(marc_security_rogue PRIVATE marc::bus marc::warnings)
target_include_directories(marc_security_rogue PRIVATE ${PROJECT_SOURCE_DIR}/tests)
marc_add_gtest(marc_integration_security LABEL integration TIMEOUT 180
  PROPERTIES FIXTURES_REQUIRED marc_trained
  TWO_THIRDS Security.ChaosKillsTheProcessesOfASecureSystemAndEachComesBackAuthenticated
  SOURCES security_test.cpp
  LIBS marc::security marc::bus marc::train)
target_include_directories(marc_integration_security PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(marc_integration_security PRIVATE MARC_CAPTURE_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/capture")
add_dependencies(marc_integration_security marc marc_security_rogue marc_svc_plant marc_svc_estimator marc_svc_navigator
                 marc_svc_fbl marc_svc_planner marc_svc_monitor marc_svc_control)

# Who may give orders with security off (issue 23 §2, issue 20 item 5): plain missions with
# rogues of marc_security_rogue beside them, each claiming an identity without the role.
marc_add_gtest(marc_integration_writer_roles LABEL integration TIMEOUT 180
  PROPERTIES FIXTURES_REQUIRED marc_trained
  SOURCES writer_roles_test.cpp
  LIBS marc::bus marc::train)
target_include_directories(marc_integration_writer_roles PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(marc_integration_writer_roles marc marc_security_rogue marc_svc_plant marc_svc_estimator
                 marc_svc_navigator marc_svc_fbl marc_svc_planner marc_svc_monitor marc_svc_control)
