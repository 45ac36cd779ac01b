# install() and the Debian package (issue 21).
#
#   cmake --install build --prefix /usr/local [--strip]      the binaries and their data
#   (cd build && cpack -G DEB)                                build/marc_<version>_<arch>.deb
#
# Layout (GNUInstallDirs): bin/marc and the processes it starts (marc-plant, marc-planner, ...);
# share/marc/qos/marc.qos.yaml, share/marc/systems/*.yaml, share/marc/idl/*.idl; the docs in
# share/doc/marc. An installed binary finds its data relative to itself (<exe>/../share/marc,
# marc/base/paths.hpp), before the source tree it was built from; MARC_QOS_FILE and
# MARC_SYSTEMS_DIR override both. Our libraries are static: the binaries need only the
# Debian runtime libraries, which dpkg-shlibdeps turns into the package's Depends.
#
# The CMake package (component `dev`): find_package(marc) gives marc::types, marc::bus, marc::plant,
# marc::brains (and marc::brains_monitor / _control / _planner), marc::base, with their headers in
# include/marc and fastddsgen's class headers in include/marc/generated. The libraries are
# static, so the package finds again what they link (cmake/marcConfig.cmake.in). An agent of
# your own: services/examples/odometer (docs/deployment.md).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(_marc_bins marc)
foreach(role plant estimator navigator fbl planner monitor control)
  if(TARGET marc_svc_${role})
    list(APPEND _marc_bins marc_svc_${role})
  endif()
endforeach()
if(TARGET marc)
  install(TARGETS ${_marc_bins} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
endif()

set(_marc_export marc_warnings marc_base)
foreach(t marc_types marc_bus marc_plant marc_brains_monitor marc_brains_control marc_brains_planner marc_brains)
  if(TARGET ${t})
    list(APPEND _marc_export ${t})
  endif()
endforeach()
foreach(t ${_marc_export})  # marc_bus -> marc::bus
  string(REGEX REPLACE "^marc_" "" _name ${t})
  set_target_properties(${t} PROPERTIES EXPORT_NAME ${_name})
endforeach()
install(TARGETS ${_marc_export} EXPORT marcTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/services/base/include/ ${PROJECT_SOURCE_DIR}/services/bus/include/
                  ${PROJECT_SOURCE_DIR}/services/brains/include/ ${PROJECT_SOURCE_DIR}/plant/include/
                  ${PROJECT_SOURCE_DIR}/idl/include/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev FILES_MATCHING PATTERN "*.hpp")
if(TARGET marc_types)
  install(FILES ${MARC_GEN_DIR}/marc/types/reflect_gen.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/marc/types
          COMPONENT dev)
  install(DIRECTORY ${MARC_GEN_DIR}/fastdds/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/marc/generated/fastdds
          COMPONENT dev FILES_MATCHING PATTERN "*.h" PATTERN "*PubSubTypes.h" EXCLUDE)
endif()
# `--strip` (and cpack, CPACK_STRIP_FILES) strips executables only; the static libraries' debug
# info (~100 MB of the ~110 MB installed) goes too, their symbol tables stay (strip -g).
set(_marc_strip_code [[
  if(CMAKE_INSTALL_DO_STRIP)
    file(GLOB _marc_archives "$ENV{DESTDIR}${CMAKE_INSTALL_PREFIX}/@MARC_STRIP_LIBDIR@/libmarc_*.a")
    foreach(_a ${_marc_archives})
      execute_process(COMMAND "@MARC_STRIP_TOOL@" -g "${_a}" RESULT_VARIABLE _rc)
      if(NOT _rc EQUAL 0)
        message(FATAL_ERROR "strip -g ${_a} failed (${_rc})")
      endif()
    endforeach()
  endif()
]])
set(MARC_STRIP_LIBDIR ${CMAKE_INSTALL_LIBDIR})
set(MARC_STRIP_TOOL ${CMAKE_STRIP})
string(CONFIGURE "${_marc_strip_code}" _marc_strip_code @ONLY)
install(CODE "${_marc_strip_code}" COMPONENT dev)
install(EXPORT marcTargets NAMESPACE marc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/marc COMPONENT dev)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/marcConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/cmake/marcConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/marc)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cmake/marcConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/cmake/marcConfig.cmake ${CMAKE_BINARY_DIR}/cmake/marcConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/marc COMPONENT dev)

install(FILES ${PROJECT_SOURCE_DIR}/qos/marc.qos.yaml DESTINATION ${CMAKE_INSTALL_DATADIR}/marc/qos COMPONENT runtime)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/services/launch/systems/ DESTINATION ${CMAKE_INSTALL_DATADIR}/marc/systems
        COMPONENT runtime FILES_MATCHING PATTERN "*.yaml")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/idl/ DESTINATION ${CMAKE_INSTALL_DATADIR}/marc/idl
        COMPONENT runtime FILES_MATCHING PATTERN "*.idl")
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime
        FILES_MATCHING PATTERN "*.md")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/services/examples/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples COMPONENT dev)

# ---- cpack -G DEB ------------------------------------------------------------
# Two packages: marc (component runtime: the binaries and their data) and marc-dev (component
# dev: headers, static libraries, the CMake package, the example), which depends on marc and on
# the -dev packages the headers and libraries need.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME marc)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "marc")
set(CPACK_PACKAGE_CONTACT "marc developers <marc-dev@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "distributed multi-agent reconfigurable control on DDS (Fast DDS and Cyclone DDS)")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)  # RelWithDebInfo binaries are ~40 MB each with their debug info
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime dev)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME marc)
set(CPACK_DEBIAN_DEV_PACKAGE_NAME marc-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
    "marc (= ${PROJECT_VERSION}), libfastrtps-dev, libfastcdr-dev, cyclonedds-dev, libeigen3-dev, libyaml-cpp-dev, nlohmann-json3-dev, libsqlite3-dev, libssl-dev")
set(CPACK_COMPONENT_DEV_DESCRIPTION "marc's headers, static libraries and CMake package (find_package(marc))")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # Depends from the binaries' NEEDED (dpkg-shlibdeps)
# Not linked but used: gnuplot draws marc train's and marc report's PNG curves; iproute2 and
# nftables carry marc chaos's network faults and the multi-host namespaces.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "gnuplot-nox, iproute2, nftables")
include(CPack)
