# marc::launch — SYSTEM.yaml and the supervisor of `marc launch`.
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_library(marc_launch src/system.cpp src/supervisor.cpp src/chaos.cpp src/netlab.cpp src/systemd.cpp)
add_library(marc::launch ALIAS marc_launch)
target_include_directories(marc_launch PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(marc_launch PUBLIC marc::service PRIVATE marc::brains yaml-cpp nlohmann_json::nlohmann_json marc::warnings)
target_compile_definitions(marc_launch PRIVATE
  MARC_SOURCE_SYSTEMS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/systems")
