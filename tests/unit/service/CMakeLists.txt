marc_add_gtest(marc_unit_service LABEL unit SOURCES convert_test.cpp drive_test.cpp LIBS marc::service)
marc_add_gtest(marc_unit_agents_common LABEL unit SOURCES assemble_parts_test.cpp controller_idl_test.cpp
  LIBS marc_agents_common)
