marc_add_gtest(marc_unit_bus LABEL unit SOURCES qos_test.cpp vendor_test.cpp LIBS marc::bus)
