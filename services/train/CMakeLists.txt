# marc::train — `marc train` in-process (no DDS): the plant as a learning environment for the
# 4 control agents, the training driver with its files (controller JSON, learning-curve CSV and
# PNG), the `marc train` sub-command, and the plant -> monitor glue.
find_package(CLI11 REQUIRED)

add_library(marc_train
  src/plant_environment.cpp
  src/goal_task.cpp
  src/monitor_input.cpp
  src/monitored_task.cpp
  src/train.cpp
  src/train_cli.cpp)
add_library(marc::train ALIAS marc_train)
target_include_directories(marc_train PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(marc_train PUBLIC marc::plant marc::brains CLI11::CLI11
                      PRIVATE marc::warnings)
target_compile_features(marc_train PUBLIC cxx_std_20)
