# marc::base — the vocabulary every library shares, plain or DDS: marc::Status (expected
# failures) and MARC_CHECK (invariants, on in every build). Header-only.
add_library(marc_base INTERFACE)
add_library(marc::base ALIAS marc_base)
target_include_directories(marc_base INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_compile_features(marc_base INTERFACE cxx_std_20)
# --version of every binary (marc/base/cli.hpp's users).
target_compile_definitions(marc_base INTERFACE MARC_VERSION="${PROJECT_VERSION}")
