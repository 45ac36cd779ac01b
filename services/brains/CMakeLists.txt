# marc::brains — the agents' algorithms as plain C++20 libraries (no DDS, no plant).
#   marc::brains_monitor  : db4 DWT, wavelet denoising, FuzzyART, the 7-network monitor
#   marc::brains_control  : policy network, multiagent direct policy search, trainer, controller I/O
#   marc::brains_planner  : planner rule table, resource/solution memory in SQLite (WAL)
#   marc::brains          : all three
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json REQUIRED)

add_library(marc_brains_monitor
  src/wavelet.cpp
  src/fuzzy_art.cpp
  src/monitor.cpp
  src/synthetic.cpp)
target_link_libraries(marc_brains_monitor PUBLIC Eigen3::Eigen marc::base PRIVATE nlohmann_json::nlohmann_json marc::warnings)

add_library(marc_brains_control
  src/policy_network.cpp
  src/control_agent.cpp
  src/trainer.cpp
  src/online_learning.cpp
  src/episodic_search.cpp
  src/controller.cpp)
target_link_libraries(marc_brains_control PUBLIC Eigen3::Eigen marc::base
                      PRIVATE nlohmann_json::nlohmann_json marc::warnings)

add_library(marc_brains_planner
  src/planner.cpp
  src/planner_ft.cpp
  src/write_ahead.cpp
  src/memory_store.cpp)
target_link_libraries(marc_brains_planner PUBLIC marc::brains_control
                      PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json marc::warnings)

foreach(part monitor control planner)
  add_library(marc::brains_${part} ALIAS marc_brains_${part})
  target_include_directories(marc_brains_${part} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                             $<INSTALL_INTERFACE:include>)
  target_compile_features(marc_brains_${part} PUBLIC cxx_std_20)
endforeach()

add_library(marc_brains INTERFACE)
add_library(marc::brains ALIAS marc_brains)
target_link_libraries(marc_brains INTERFACE marc::brains_monitor marc::brains_control
                      marc::brains_planner)
