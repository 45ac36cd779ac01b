# Tests by level: unit (no DDS), integration (processes over DDS on loopback), system
# (scenarios, chaos, netns hosts). Benchmarks live in bench/ and run via scripts/bench.
set(_levels unit bench)
if(MARC_BUILD_DDS)
  list(APPEND _levels integration system)
endif()
foreach(level ${_levels})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${level}/CMakeLists.txt)
    add_subdirectory(${level})
  endif()
endforeach()
