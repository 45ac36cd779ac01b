marc_add_gtest(marc_unit_types LABEL unit SOURCES types_test.cpp cdr_check_test.cpp LIBS marc::types)
target_include_directories(marc_unit_types PRIVATE ${PROJECT_SOURCE_DIR}/tests)
