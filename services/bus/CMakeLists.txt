# marc::bus — vendor-neutral interface (include/, src/) and one folder per vendor backend.
# Vendor headers are included only by the sources in fastdds/ and cyclonedds/; the public
# headers in include/ know no vendor.
find_package(fastrtps 2.9 REQUIRED)
find_package(CycloneDDS 0.10 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)  # only to keep libcrypto alive until exit (security.cpp)

set(own_srcs src/bus.cpp src/qos.cpp src/net.cpp src/tool_qos.cpp src/yaml_keys.cpp src/security.cpp src/roles.cpp
             fastdds/fastdds_backend.cpp cyclonedds/cyclone_backend.cpp
             memory/memory_backend.cpp)
add_library(marc_bus ${own_srcs} ${MARC_FASTDDS_GEN_SRCS} ${MARC_CYCLONE_GEN_SRCS})
add_library(marc::bus ALIAS marc_bus)
add_dependencies(marc_bus marc_idl_gen)
target_include_directories(marc_bus PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
                           PRIVATE fastdds cyclonedds)
target_link_libraries(marc_bus PUBLIC marc::types Threads::Threads
                      PRIVATE marc::base yaml-cpp fastrtps CycloneDDS::ddsc OpenSSL::Crypto)
target_compile_definitions(marc_bus PRIVATE
  MARC_SOURCE_QOS_FILE="${PROJECT_SOURCE_DIR}/qos/marc.qos.yaml")
target_compile_features(marc_bus PUBLIC cxx_std_20)
marc_warn_sources(${own_srcs})
