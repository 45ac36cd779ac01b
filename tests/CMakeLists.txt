# Tests by level: unit (no DDS), integration (processes over DDS on loopback), system
# (scenarios, chaos, netns hosts). Benchmarks live in bench/ and run via scripts/bench.
foreach(level unit integration system bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${level}/CMakeLists.txt)
    add_subdirectory(${level})
  endif()
endforeach()
