# The system's processes: each one DDS participant, a thin wrapper over a plain library.
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)

add_library(marc_service
  runtime/src/runtime.cpp
  runtime/src/convert.cpp
  runtime/src/mission.cpp
  runtime/src/controller_inputs.cpp)
add_library(marc::service ALIAS marc_service)
target_include_directories(marc_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/runtime/include)
target_link_libraries(marc_service PUBLIC marc::base marc::bus marc::plant CLI11::CLI11 spdlog::spdlog
                      PRIVATE marc::warnings)

# marc::apps — each role's logic as a class (services/apps/<role>/{include,src}), which a test
# runs in-process on any bus backend; the processes below are options -> App -> run().
set(_app_roles plant estimator fbl navigator control monitor planner)
set(_app_srcs agents/agents_common.cpp)
foreach(role ${_app_roles})
  list(APPEND _app_srcs ${role}/src/${role}.cpp)
endforeach()
add_library(marc_apps ${_app_srcs})
add_library(marc::apps ALIAS marc_apps)
target_include_directories(marc_apps PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/agents)
foreach(role ${_app_roles})
  target_include_directories(marc_apps PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/${role}/include)
endforeach()
target_link_libraries(marc_apps PUBLIC marc::service marc::brains marc::train PRIVATE marc::warnings)

# build/bin/marc-plant, marc-estimator, ... (git-style: `marc` is the front door, these are the
# processes it and the supervisor start).
foreach(role ${_app_roles})
  add_executable(marc_svc_${role} ${role}/${role}_main.cpp)
  set_target_properties(marc_svc_${role} PROPERTIES OUTPUT_NAME marc-${role})
  target_link_libraries(marc_svc_${role} PRIVATE marc::apps marc::warnings)
endforeach()
