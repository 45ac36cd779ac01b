cmake_minimum_required(VERSION 3.25)
project(marc VERSION 0.1.0 LANGUAGES C CXX)

# ---- global settings -------------------------------------------------------
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(MARC_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(MARC_BUILD_DDS "Build the IDL types, the DDS bus and the services (OFF: plain libraries only)" ON)
option(MARC_BUILD_LIBS "Build the plain libraries (plant, brains)" ON)
option(MARC_BUILD_RECORD "Build the recording library (MCAP) and its tools" ON)
set(MARC_SANITIZE "" CACHE STRING "Sanitizers to enable, e.g. address,undefined")

# Warnings for our own targets only (generated vendor code is compiled without them).
add_library(marc_warnings INTERFACE)
add_library(marc::warnings ALIAS marc_warnings)
target_compile_options(marc_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local
                       -Wnon-virtual-dtor -Wno-missing-field-initializers)
if(MARC_WERROR)
  target_compile_options(marc_warnings INTERFACE -Werror)
endif()
# Our warnings on chosen sources of a target that also compiles generated vendor code (which
# has its own habits and is not ours to fix).
function(marc_warn_sources)
  get_target_property(_warn marc_warnings INTERFACE_COMPILE_OPTIONS)
  set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS "${_warn}")
endfunction()
if(MARC_SANITIZE)
  add_compile_options(-fsanitize=${MARC_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${MARC_SANITIZE})
endif()

# ---- dependencies (Debian 12 packages; see docs/dependencies.md) -----------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
include(GoogleTest)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(MarcTesting)
enable_testing()

# ---- the rooms -------------------------------------------------------------
if(MARC_BUILD_DDS)
  add_subdirectory(idl)     # types: generated for both vendors from idl/*.idl
endif()
if(MARC_BUILD_LIBS)
  add_subdirectory(plant)   # the world: rover, sensors, faults, estimator (no DDS)
endif()
add_subdirectory(services)  # bus layer, agent brains (no DDS), processes, CLI
add_subdirectory(tests)
include(MarcInstall)        # install() and cpack -G DEB (docs/deployment.md)
