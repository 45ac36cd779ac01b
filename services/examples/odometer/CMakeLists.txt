# An agent of your own, built against an installed marc (find_package(marc)), not in marc's tree:
#
#   cmake -S services/examples/odometer -B /tmp/odo -DCMAKE_PREFIX_PATH=/usr/local
#   cmake --build /tmp/odo && cmake --install /tmp/odo --prefix /usr/local
#   marc-odometer --domain 7 --count 500        # beside a running system on domain 7
#
# Installed under marc's prefix, it finds marc's QoS file by itself (<exe>/../share/marc).
cmake_minimum_required(VERSION 3.25)
project(marc_odometer LANGUAGES CXX)

find_package(marc 0.1 REQUIRED)

add_executable(marc-odometer odometer.cpp)
target_link_libraries(marc-odometer PRIVATE marc::bus)
install(TARGETS marc-odometer RUNTIME DESTINATION bin)
