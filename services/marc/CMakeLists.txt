# `marc`: the command-line front door.
find_package(CLI11 REQUIRED)
add_executable(marc main.cpp topic_cmds.cpp mission_cmds.cpp launch_cmds.cpp record_cmds.cpp bridge_cmds.cpp report_cmds.cpp security_cmds.cpp)
target_link_libraries(marc PRIVATE marc::base marc::service marc::launch marc::train marc::record marc::record_live marc::bridge marc::security CLI11::CLI11
                      marc::warnings)
