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
target_link_libraries(marc_service PUBLIC marc::bus marc::plant CLI11::CLI11 spdlog::spdlog
                      PRIVATE marc::warnings)

# build/bin/marc-plant, marc-estimator, ... (git-style: `marc` is the front door, these are the
# processes it and the supervisor start).
foreach(svc plant estimator fbl)
  add_executable(marc_svc_${svc} ${svc}/${svc}_main.cpp)
  set_target_properties(marc_svc_${svc} PROPERTIES OUTPUT_NAME marc-${svc})
  target_link_libraries(marc_svc_${svc} PRIVATE marc::service marc::warnings)
endforeach()

# The agents: planner, monitor, control (--wheel k); they also wrap the brains.
add_library(marc_agents_common STATIC agents/agents_common.cpp)
target_include_directories(marc_agents_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/agents)
target_link_libraries(marc_agents_common PUBLIC marc::service marc::brains marc::train PRIVATE marc::warnings)
# The navigator runs the schedule of online learning sessions (brains::OnlineSession).
foreach(agent planner monitor control navigator)
  add_executable(marc_svc_${agent} ${agent}/${agent}_main.cpp)
  set_target_properties(marc_svc_${agent} PROPERTIES OUTPUT_NAME marc-${agent})
  target_link_libraries(marc_svc_${agent} PRIVATE marc_agents_common marc::warnings)
endforeach()
