# marc::train — `marc train` in-process (no DDS): the plant as a learning environment for the
# 4 control agents, the training driver with its files (controller JSON, learning-curve CSV and
# PNG), the `marc train` sub-command, the plant -> monitor glue, and the thesis comparison
# in-process: the trajectory-tracking task and the delay sweeps (docs/thesis-results.md).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

add_library(marc_train
  src/plant_environment.cpp
  src/goal_task.cpp
  src/monitor_input.cpp
  src/monitored_task.cpp
  src/train.cpp
  src/train_cli.cpp
  src/tracking_task.cpp
  src/delay_sweep.cpp
  src/delay_sweep_cli.cpp
  src/fault_sweep.cpp
  src/fault_sweep_cli.cpp
  src/controller_check.cpp)
add_library(marc::train ALIAS marc_train)
target_include_directories(marc_train PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(marc_train PUBLIC marc::plant marc::brains CLI11::CLI11
                      PRIVATE nlohmann_json::nlohmann_json marc::warnings)
target_compile_features(marc_train PUBLIC cxx_std_20)

# marc_delay_sweep (build/bin): the delay sweeps of docs/thesis-results.md, in-process.
add_executable(marc_delay_sweep tools/delay_sweep_main.cpp)
target_link_libraries(marc_delay_sweep PRIVATE marc::base marc::train marc::warnings)

# marc_fault_sweep (build/bin): which actuator faults need a new controller (issue 19 item 1).
add_executable(marc_fault_sweep tools/fault_sweep_main.cpp)
target_link_libraries(marc_fault_sweep PRIVATE marc::base marc::train marc::warnings)
