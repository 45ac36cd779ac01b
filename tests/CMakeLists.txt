# Tests by level: unit (no DDS), integration (processes over DDS on loopback), system
# (scenarios, chaos, netns hosts). Benchmarks live in bench/ and run via scripts/bench.
# Shared test support: headers in support/, and the counting operator new (one copy for every
# binary that proves a path allocation-free).
add_library(marc_test_alloc OBJECT support/alloc_counter.cpp)
target_include_directories(marc_test_alloc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(marc_test_alloc PRIVATE marc::warnings)
# Each test process's own scratch directory (exported as TMPDIR, removed when every test passed).
add_library(marc_test_scratch OBJECT support/scratch.cpp)
target_link_libraries(marc_test_scratch PRIVATE GTest::gtest marc::warnings)

set(_levels unit bench)
if(MARC_BUILD_DDS)
  list(APPEND _levels integration system)
endif()
foreach(level ${_levels})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${level}/CMakeLists.txt)
    add_subdirectory(${level})
  endif()
endforeach()
