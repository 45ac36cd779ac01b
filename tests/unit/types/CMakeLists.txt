marc_add_gtest(marc_unit_types LABEL unit SOURCES types_test.cpp LIBS marc::types)
