add_executable(marc_bench_system system_bench.cpp)
target_link_libraries(marc_bench_system PRIVATE marc::train marc::bus marc::warnings)
target_include_directories(marc_bench_system PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(marc_bench_system marc marc_svc_plant marc_svc_estimator marc_svc_navigator marc_svc_planner
                 marc_svc_monitor marc_svc_control marc_bus_peer)
