# Unit tests of `marc train` (plant + brains in-process, no DDS). The trained-controller test
# trains once (~10 s in Release); gnuplot (gnuplot-nox) is optional: the PNG test skips without.
find_package(nlohmann_json REQUIRED)
marc_add_gtest(marc_unit_train LABEL unit
  SOURCES
    plant_environment_test.cpp
    monitor_plant_test.cpp
    monitored_task_test.cpp
    train_test.cpp
    controller_check_test.cpp
  LIBS marc::train marc_test_alloc nlohmann_json::nlohmann_json
  PROPERTIES FIXTURES_REQUIRED marc_trained
  TIMEOUT 300)
target_include_directories(marc_unit_train PRIVATE ${PROJECT_SOURCE_DIR}/tests)
# The seed-3 controller of tests/support/trained.hpp, trained once before the tests that use it
# (FIXTURES_REQUIRED marc_trained): they would otherwise all start at once and wait on its lock
# for the ~8 s it takes, their slots idle. A cache hit when it is already there.
add_test(NAME marc_trained_controller COMMAND marc_unit_train --gtest_filter=TrainedCache.Warm)
set_tests_properties(marc_trained_controller PROPERTIES FIXTURES_SETUP marc_trained LABELS "unit;integration"
                     PROCESSORS 3 COST 1000 TIMEOUT 120)

# The trajectory-tracking task and the delay sweeps (docs/thesis-results.md): trains the default
# controller once (marc train --seed 3, ~9 s), then ~60 runs of 60 s simulated (~20 ms each).
marc_add_gtest(marc_unit_train_tracking LABEL unit
  SOURCES
    tracking_task_test.cpp
    fault_sweep_test.cpp
  LIBS marc::train nlohmann_json::nlohmann_json
  PROPERTIES FIXTURES_REQUIRED marc_trained
  TIMEOUT 120)
target_include_directories(marc_unit_train_tracking PRIVATE ${PROJECT_SOURCE_DIR}/tests)
