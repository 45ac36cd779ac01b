marc_add_benchmark(marc_bench_types SOURCES bench_types.cpp LIBS marc::types marc_test_alloc)
