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
include(GNUInstallDirs)

set(_marc_bins marc)
foreach(role plant estimator navigator fbl planner monitor control)
  if(TARGET marc_svc_${role})
    list(APPEND _marc_bins marc_svc_${role})
  endif()
endforeach()
if(TARGET marc)
  install(TARGETS ${_marc_bins} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(FILES ${PROJECT_SOURCE_DIR}/qos/marc.qos.yaml DESTINATION ${CMAKE_INSTALL_DATADIR}/marc/qos)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/services/launch/systems/ DESTINATION ${CMAKE_INSTALL_DATADIR}/marc/systems
        FILES_MATCHING PATTERN "*.yaml")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/idl/ DESTINATION ${CMAKE_INSTALL_DATADIR}/marc/idl
        FILES_MATCHING PATTERN "*.idl")
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} FILES_MATCHING PATTERN "*.md")

# ---- cpack -G DEB ------------------------------------------------------------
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
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # Depends from the binaries' NEEDED (dpkg-shlibdeps)
# Not linked but used: gnuplot draws marc train's and marc report's PNG curves; iproute2 and
# nftables carry marc chaos's network faults and the multi-host namespaces.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "gnuplot-nox, iproute2, nftables")
include(CPack)
