# marc_add_gtest(<target> LABEL <label> SOURCES <src...> LIBS <libs...> [TIMEOUT <s>]
#                [PROPERTIES <name> <value>...])   (more test properties, e.g. FIXTURES_REQUIRED)
#                [SERIAL <Suite.Test>...]          (run alone: RUN_SERIAL, see below)
# One GoogleTest binary; every TEST is its own ctest entry (gtest_discover_tests),
# labelled so `ctest -L unit|integration|system|soak` selects a level.
function(marc_add_gtest target)
  cmake_parse_arguments(ARG "" "LABEL;TIMEOUT" "SOURCES;LIBS;PROPERTIES;SERIAL" ${ARGN})
  if(NOT ARG_LABEL)
    set(ARG_LABEL unit)
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  add_executable(${target} ${ARG_SOURCES} $<TARGET_OBJECTS:marc_test_scratch>)
  target_link_libraries(${target} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main GTest::gmock
                        marc::warnings)
  # tests/support/trained.hpp keeps the seed-3 controller here, one per build of each binary.
  target_compile_definitions(${target} PRIVATE MARC_TEST_CACHE_DIR="${CMAKE_BINARY_DIR}/test-cache")
  # SERIAL: tests whose measured figure is load-dependent run with nothing beside them
  # (RUN_SERIAL); the others of the binary discover without them (disjoint filters, same names).
  set(_filter "")
  if(ARG_SERIAL)
    list(JOIN ARG_SERIAL ":" _serial)
    set(_filter TEST_FILTER "-${_serial}")
    gtest_discover_tests(${target}
      DISCOVERY_TIMEOUT 60
      TEST_FILTER "${_serial}"
      PROPERTIES LABELS ${ARG_LABEL} TIMEOUT ${ARG_TIMEOUT} RUN_SERIAL TRUE ${ARG_PROPERTIES})
  endif()
  gtest_discover_tests(${target}
    DISCOVERY_TIMEOUT 60
    ${_filter}
    PROPERTIES LABELS ${ARG_LABEL} TIMEOUT ${ARG_TIMEOUT} ${ARG_PROPERTIES})
  # Tests find the other executables beside their own binary (tests/support/process.hpp).
endfunction()

# marc_add_benchmark(<target> SOURCES <src...> LIBS <libs...>): Google Benchmark binary in bin/.
function(marc_add_benchmark target)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_LIBS} benchmark::benchmark marc::warnings)
endfunction()
