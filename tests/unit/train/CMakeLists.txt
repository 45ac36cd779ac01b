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
  TIMEOUT 300)
target_include_directories(marc_unit_train PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# The trajectory-tracking task and the delay sweeps (docs/thesis-results.md): trains the default
# controller once (marc train --seed 3, ~9 s), then ~60 runs of 60 s simulated (~20 ms each).
marc_add_gtest(marc_unit_train_tracking LABEL unit
  SOURCES
    tracking_task_test.cpp
    fault_sweep_test.cpp
  LIBS marc::train nlohmann_json::nlohmann_json
  TIMEOUT 120)
target_include_directories(marc_unit_train_tracking PRIVATE ${PROJECT_SOURCE_DIR}/tests)
