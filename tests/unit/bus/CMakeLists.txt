marc_add_gtest(marc_unit_bus LABEL unit SOURCES qos_test.cpp vendor_test.cpp decode_fuzz_test.cpp
               memory_bus_test.cpp tool_qos_test.cpp writer_check_test.cpp
               LIBS marc::bus marc_test_alloc)
target_include_directories(marc_unit_bus PRIVATE ${PROJECT_SOURCE_DIR}/tests)
