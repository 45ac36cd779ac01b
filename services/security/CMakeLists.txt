# marc::security — the DDS Security keystore (`marc security`): X.509 and S/MIME with OpenSSL's
# libcrypto (Debian's libssl-dev), the permissions of every role from one table (grants.cpp).
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
set(own_srcs src/keystore.cpp src/grants.cpp)
add_library(marc_security ${own_srcs})
add_library(marc::security ALIAS marc_security)
target_include_directories(marc_security PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(marc_security PUBLIC marc::bus PRIVATE OpenSSL::Crypto marc::warnings)
marc_warn_sources(${own_srcs})
