# marc::bus — vendor-neutral interface (include/, src/) and one folder per vendor backend.
# Vendor headers are included only by the backend folders.
find_package(fastrtps 2.9 REQUIRED)
find_package(CycloneDDS 0.10 REQUIRED)
find_package(yaml-cpp REQUIRED)

add_library(marc_bus_fastdds STATIC fastdds/fastdds_backend.cpp ${MARC_FASTDDS_GEN_SRCS})
target_include_directories(marc_bus_fastdds PRIVATE fastdds)
target_link_libraries(marc_bus_fastdds PUBLIC marc::types PRIVATE fastrtps)
add_dependencies(marc_bus_fastdds marc_idl_gen)

add_library(marc_bus_cyclonedds STATIC cyclonedds/cyclone_backend.cpp ${MARC_CYCLONE_GEN_SRCS})
target_include_directories(marc_bus_cyclonedds PRIVATE cyclonedds)
target_link_libraries(marc_bus_cyclonedds PUBLIC marc::types PRIVATE CycloneDDS::ddsc)
add_dependencies(marc_bus_cyclonedds marc_idl_gen)
foreach(t marc_bus_fastdds marc_bus_cyclonedds)
  target_include_directories(${t} PRIVATE include)
  target_compile_features(${t} PUBLIC cxx_std_20)
endforeach()
# Warnings on our backend sources only (the generated vendor code has its own habits).
set_source_files_properties(fastdds/fastdds_backend.cpp cyclonedds/cyclone_backend.cpp
                            PROPERTIES COMPILE_OPTIONS "-Wall;-Wextra")

add_library(marc_bus src/bus.cpp src/qos.cpp src/net.cpp)
add_library(marc::bus ALIAS marc_bus)
target_include_directories(marc_bus PUBLIC include)
target_link_libraries(marc_bus PUBLIC marc::types Threads::Threads
                      PRIVATE yaml-cpp marc_bus_fastdds marc_bus_cyclonedds marc::warnings)
target_compile_definitions(marc_bus PRIVATE
  MARC_SOURCE_QOS_FILE="${PROJECT_SOURCE_DIR}/qos/marc.qos.yaml")
target_compile_features(marc_bus PUBLIC cxx_std_20)
