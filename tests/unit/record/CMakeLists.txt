# Unit tests of marc::record (MCAP files, no DDS), and Record.NodeReadsOurMcap: the files read
# back by the standard TypeScript tooling (@mcap/core + @foxglove/omgidl-serialization; it runs
# `npm ci` from tests/tools/mcap_node into the build dir, so it needs the npm registry or its
# cache: labelled integration).
marc_add_gtest(marc_unit_record LABEL unit
  SOURCES
    mcap_roundtrip_test.cpp
    mcap_recovery_test.cpp
    mcap_stream_test.cpp
  LIBS marc::record)

find_package(nlohmann_json REQUIRED)
add_executable(marc_record_node_fixture node_fixture.cpp)
target_link_libraries(marc_record_node_fixture PRIVATE marc::record nlohmann_json::nlohmann_json
                      marc::warnings)

find_program(MARC_NODE node)
find_program(MARC_NPM npm)
set(_node_dir ${PROJECT_SOURCE_DIR}/tests/tools/mcap_node)
add_test(NAME Record.NodeReadsOurMcap
  COMMAND ${CMAKE_COMMAND}
    -DNODE=${MARC_NODE} -DNPM=${MARC_NPM}
    -DSRC=${_node_dir}
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/mcap_node
    -DFIXTURE=$<TARGET_FILE:marc_record_node_fixture>
    -P ${CMAKE_CURRENT_SOURCE_DIR}/node_reads_our_mcap.cmake)
set_tests_properties(Record.NodeReadsOurMcap PROPERTIES LABELS integration TIMEOUT 300 PROCESSORS 3)

# The MCAP project's reader conformance inputs (tests/data/mcap-conformance, MIT, rebuilt from
# their Git LFS pointers and JSON by tests/tools/mcap_conformance_inputs.py: README there): every
# file streamed record by record and, where its summary indexes it, read through McapReader.
add_executable(marc_mcap_conformance mcap_conformance.cpp)
target_link_libraries(marc_mcap_conformance PRIVATE marc::record nlohmann_json::nlohmann_json marc::warnings)
add_test(NAME Record.McapConformance
  COMMAND marc_mcap_conformance ${PROJECT_SOURCE_DIR}/tests/data/mcap-conformance)
set_tests_properties(Record.McapConformance PROPERTIES LABELS unit TIMEOUT 120 PROCESSORS 3)

# marc::record_live (Recorder, Player) on the in-memory bus: no DDS vendor, no process.
if(TARGET marc::record_live)
  marc_add_gtest(marc_unit_record_live LABEL unit
    SOURCES live_test.cpp
    LIBS marc::record_live marc::record)
  target_include_directories(marc_unit_record_live PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endif()
