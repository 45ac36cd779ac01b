marc_add_benchmark(marc_bench_brains SOURCES bench_brains.cpp LIBS marc::brains marc::train)
