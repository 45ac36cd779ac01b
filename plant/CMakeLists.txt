# The world (no DDS): rover dynamics, motors, sensors, faults, estimator, navigator, action
# filter, Fbl baseline, the Kozlowski-Pazderski tracking controller and its reference
# trajectories, and the in-process Simulation. Plain C++20 + Eigen.
add_library(marc_plant
  src/action_filter.cpp
  src/ekf.cpp
  src/encoder_filter.cpp
  src/error_models.cpp
  src/faults.cpp
  src/fbl.cpp
  src/kp_tracking.cpp
  src/navigator.cpp
  src/rover.cpp
  src/sensors.cpp
  src/simulation.cpp
  src/tracking.cpp
  src/trajectory.cpp
  src/world.cpp
)
add_library(marc::plant ALIAS marc_plant)
target_include_directories(marc_plant PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(marc_plant PUBLIC Eigen3::Eigen marc::base PRIVATE marc::warnings)
target_compile_features(marc_plant PUBLIC cxx_std_20)
