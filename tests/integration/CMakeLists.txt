# Integration tests: processes over DDS on loopback, each test on its own domain id
# (tests/integration/domains.hpp) so ctest can run them in parallel.
add_executable(marc_bus_peer peer.cpp)
target_link_libraries(marc_bus_peer PRIVATE marc::bus marc::warnings)
target_include_directories(marc_bus_peer PRIVATE ${PROJECT_SOURCE_DIR}/tests)

marc_add_gtest(marc_integration_bus LABEL integration TIMEOUT 90
  SOURCES bus_interop_test.cpp bus_qos_readback_test.cpp
  LIBS marc::bus)
target_include_directories(marc_integration_bus PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(marc_integration_bus marc_bus_peer)
