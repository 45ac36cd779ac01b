marc_add_gtest(marc_unit_service LABEL unit SOURCES convert_test.cpp drive_test.cpp mission_test.cpp backlog_guard_test.cpp
  controller_inputs_test.cpp
  LIBS marc::service)
target_include_directories(marc_unit_service PRIVATE ${PROJECT_SOURCE_DIR}/tests)
marc_add_gtest(marc_unit_agents_common LABEL unit SOURCES assemble_parts_test.cpp controller_idl_test.cpp inbox_test.cpp
  LIBS marc::apps)
# The roles' Apps in-process on the memory bus (issue 17).
marc_add_gtest(marc_unit_apps LABEL unit SOURCES apps_test.cpp LIBS marc::apps marc_test_alloc
  THIRD Apps.ARealtimePlantAskedToStopBringsTheRoverToRestFirst)
target_include_directories(marc_unit_apps PRIVATE ${PROJECT_SOURCE_DIR}/tests)
# The stop's deadline: a helper service process (one Cyclone participant) that does not stop
# (StopDeadline.*).
add_executable(marc_stuck_service stuck_service.cpp)
target_link_libraries(marc_stuck_service PRIVATE marc::service marc::warnings)
marc_add_gtest(marc_unit_stop_deadline LABEL integration TIMEOUT 90 SOURCES stop_deadline_test.cpp LIBS marc::service)
target_include_directories(marc_unit_stop_deadline PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(marc_unit_stop_deadline marc_stuck_service)
