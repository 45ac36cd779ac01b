find_package(nlohmann_json 3 REQUIRED)
marc_add_gtest(marc_unit_launch LABEL unit SOURCES system_test.cpp chaos_test.cpp supervisor_test.cpp systemd_test.cpp
  LIBS marc::launch nlohmann_json::nlohmann_json)

# `marc chaos --plan-only` through the marc binary (no DDS, nothing started: ~50 ms).
marc_add_gtest(marc_unit_launch_cli LABEL unit SOURCES chaos_plan_cli_test.cpp
  LIBS marc::launch nlohmann_json::nlohmann_json)
target_include_directories(marc_unit_launch_cli PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(marc_unit_launch_cli marc)
