# Benchmarks (Google Benchmark or JSON-lines drivers); run by scripts/bench SUITE.
foreach(suite plant brains bus)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/CMakeLists.txt)
    add_subdirectory(${suite})
  endif()
endforeach()
