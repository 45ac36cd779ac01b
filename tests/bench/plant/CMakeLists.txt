marc_add_benchmark(marc_bench_plant SOURCES bench_plant.cpp ../../unit/plant/alloc_counter.cpp
  LIBS marc::plant)
target_include_directories(marc_bench_plant PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../unit/plant)
