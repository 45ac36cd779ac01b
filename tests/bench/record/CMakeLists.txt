# marc_bench_record: sustained messages/s of McapWriter on one core (scripts/bench record).
add_executable(marc_bench_record bench_record.cpp)
target_link_libraries(marc_bench_record PRIVATE marc::record marc::types marc::warnings)
