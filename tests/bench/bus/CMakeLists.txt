add_executable(marc_bench_bus bus_bench.cpp)
target_link_libraries(marc_bench_bus PRIVATE marc::bus marc::warnings)
target_include_directories(marc_bench_bus PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(marc_bench_bus marc_bus_peer)
