# `marc`: the command-line front door.
find_package(CLI11 REQUIRED)
add_executable(marc main.cpp topic_cmds.cpp mission_cmds.cpp launch_cmds.cpp)
target_link_libraries(marc PRIVATE marc::service marc::launch marc::train CLI11::CLI11 marc::warnings)
