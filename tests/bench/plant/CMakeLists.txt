marc_add_benchmark(marc_bench_plant SOURCES bench_plant.cpp LIBS marc::plant marc_test_alloc)
