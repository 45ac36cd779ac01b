marc_add_gtest(marc_unit_service LABEL unit SOURCES convert_test.cpp LIBS marc::service)
