# `marc`: the command-line front door.
find_package(CLI11 REQUIRED)
# The IDL text of every type, one self-contained document, for the `omgidl` schemas of
# `marc record` (preprocessor lines dropped, files in dependency order: idl/CMakeLists.txt).
set(_schema_cpp ${CMAKE_CURRENT_BINARY_DIR}/schema_idl_text.cpp)
string(REPLACE ";" "|" _idl_arg "${MARC_IDL_FILES}")
add_custom_command(
  OUTPUT ${_schema_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${_schema_cpp} -DIDL=${_idl_arg}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_idl.cmake
  DEPENDS ${MARC_IDL_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_idl.cmake
  COMMENT "embed idl/*.idl for the MCAP schemas"
  VERBATIM)
add_executable(marc main.cpp topic_cmds.cpp mission_cmds.cpp launch_cmds.cpp record_cmds.cpp report_cmds.cpp
               ${_schema_cpp})
target_link_libraries(marc PRIVATE marc::base marc::service marc::launch marc::train marc::record marc::record_live CLI11::CLI11
                      marc::warnings)
