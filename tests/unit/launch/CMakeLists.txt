marc_add_gtest(marc_unit_launch LABEL unit SOURCES system_test.cpp LIBS marc::launch)
