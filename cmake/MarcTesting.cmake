# marc_add_gtest(<target> LABEL <label> SOURCES <src...> LIBS <libs...> [TIMEOUT <s>]
#                [PROPERTIES <name> <value>...])   (more test properties, e.g. FIXTURES_REQUIRED)
#                [SERIAL <Suite.Test>...]          (run alone: RUN_SERIAL, see below)
#                [THIRD <gtest pattern>...]        (a third of a core: one slot, see below)
#                [TWO_THIRDS <gtest pattern>...]   (two thirds of a core: two slots)
# One GoogleTest binary; every TEST is its own ctest entry (gtest_discover_tests),
# labelled so `ctest -L unit|integration|system|soak` selects a level.
#
# Slots: a ctest slot (PROCESSORS 1) is a third of a core, and scripts/test runs ctest -j (3 x
# nproc). A test that keeps a core busy for its whole run (every unit test, every lockstep
# mission: its processes step as fast as they can) takes three slots; THIRD ones are the
# realtime missions whose length the clock sets, measured at 0.04-0.45 of a core (Cyclone DDS,
# nine processes at 100 Hz), TWO_THIRDS the ones measured at 0.5-0.75 (the same on Fast DDS, a
# planner with its hot standby). So three realtime missions run where one CPU-bound test would,
# and what the tests ask of the CPU stays near the cores there are (docs/development.md has the
# figures). Under a plain `ctest -jN` the same holds with N/3 cores.
function(marc_add_gtest target)
  cmake_parse_arguments(ARG "" "LABEL;TIMEOUT" "SOURCES;LIBS;PROPERTIES;SERIAL;THIRD;TWO_THIRDS" ${ARGN})
  if(NOT ARG_LABEL)
    set(ARG_LABEL unit)
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  add_executable(${target} ${ARG_SOURCES} $<TARGET_OBJECTS:marc_test_scratch>)
  target_link_libraries(${target} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main GTest::gmock
                        marc::warnings)
  # tests/support/trained.hpp keeps the seed-3 controller here, one per build of the libraries
  # that make it (their files' identity is the key: a change to any of them trains anew).
  target_compile_definitions(${target} PRIVATE MARC_TEST_CACHE_DIR="${CMAKE_BINARY_DIR}/test-cache")
  if(TARGET marc_train)
    set(_trainer_libs "")
    foreach(_lib marc_train marc_plant marc_brains_control marc_brains_monitor marc_brains_planner)
      list(APPEND _trainer_libs "$<TARGET_FILE:${_lib}>")
    endforeach()
    list(JOIN _trainer_libs ":" _trainer_libs)
    target_compile_definitions(${target} PRIVATE MARC_TEST_TRAINER_LIBS="${_trainer_libs}")
  endif()
  # SERIAL: tests whose measured figure is load-dependent run with nothing beside them
  # (RUN_SERIAL); THIRD and TWO_THIRDS take fewer slots; the others of the binary discover without
  # them (disjoint filters, same names).
  set(_others "")
  set(_minus "")
  if(ARG_SERIAL)
    list(JOIN ARG_SERIAL ":" _serial)
    list(APPEND _others ${ARG_SERIAL})
    set(_minus "-${_serial}")
    gtest_discover_tests(${target}
      DISCOVERY_TIMEOUT 60
      TEST_FILTER "${_serial}"
      PROPERTIES LABELS ${ARG_LABEL} TIMEOUT ${ARG_TIMEOUT} RUN_SERIAL TRUE ${ARG_PROPERTIES})
  endif()
  # COST orders a run without history (a clean clone: no Testing/Temporary/CTestCostData.txt)
  # longest first as far as it is known: the realtime missions, then the other process tests,
  # then the unit tests, which fill the tail. Once ctest has timed a test, its history wins.
  if(ARG_LABEL STREQUAL "unit")
    set(_cost 1)
  else()
    set(_cost 10)
  endif()
  foreach(_group THIRD TWO_THIRDS)
    if(ARG_${_group})
      list(JOIN ARG_${_group} ":" _patterns)
      list(APPEND _others ${ARG_${_group}})
      if(_group STREQUAL "THIRD")
        set(_slots 1)
      else()
        set(_slots 2)
      endif()
      gtest_discover_tests(${target}
        DISCOVERY_TIMEOUT 60
        TEST_FILTER "${_patterns}${_minus}"
        PROPERTIES LABELS ${ARG_LABEL} TIMEOUT ${ARG_TIMEOUT} PROCESSORS ${_slots} COST 20 ${ARG_PROPERTIES})
    endif()
  endforeach()
  set(_filter "")
  if(_others)
    list(JOIN _others ":" _minus_all)
    set(_filter TEST_FILTER "-${_minus_all}")
  endif()
  gtest_discover_tests(${target}
    DISCOVERY_TIMEOUT 60
    ${_filter}
    PROPERTIES LABELS ${ARG_LABEL} TIMEOUT ${ARG_TIMEOUT} PROCESSORS 3 COST ${_cost} ${ARG_PROPERTIES})
  # Tests find the other executables beside their own binary (tests/support/process.hpp).
endfunction()

# marc_add_benchmark(<target> SOURCES <src...> LIBS <libs...>): Google Benchmark binary in bin/.
function(marc_add_benchmark target)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_LIBS} benchmark::benchmark marc::warnings)
endfunction()
