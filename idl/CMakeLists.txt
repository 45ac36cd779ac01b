# idl/: every type the system exchanges. The build generates, from the same files,
#  - fastddsgen's C++ classes  -> marc::types (the one C++ type system every service uses)
#  - fastddsgen's PubSubTypes  -> compiled into the Fast DDS backend only
#  - idlc's C types + topic descriptors -> compiled into the Cyclone DDS backend only
#  - marc_idlgen.py: reflection (names, keys, ranges, bounds) and the Cyclone converters.
# Nothing generated is committed.
find_program(FASTDDSGEN fastddsgen REQUIRED)
find_package(CycloneDDS 0.10 REQUIRED)
find_program(IDLC idlc REQUIRED)
find_package(fastcdr REQUIRED)

# Order matters: a file comes after the files it includes.
set(MARC_IDL_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/common.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/sensors.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/estimation.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/control.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/agents.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/monitor.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/mission.idl)
set(MARC_IDL_FILES ${MARC_IDL_FILES} PARENT_SCOPE)

set(gen ${CMAKE_BINARY_DIR}/generated)
set(fast_dir ${gen}/fastdds)
set(cyc_dir ${gen}/cyclone)
file(MAKE_DIRECTORY ${fast_dir} ${cyc_dir})

set(fast_type_srcs)
set(fast_pubsub_srcs)
set(cyc_srcs)
foreach(idl ${MARC_IDL_FILES})
  get_filename_component(base ${idl} NAME_WE)
  add_custom_command(
    OUTPUT ${fast_dir}/${base}.h ${fast_dir}/${base}.cxx
           ${fast_dir}/${base}PubSubTypes.h ${fast_dir}/${base}PubSubTypes.cxx
    COMMAND ${FASTDDSGEN} -replace -I ${CMAKE_CURRENT_SOURCE_DIR} -d ${fast_dir} ${idl}
            > ${fast_dir}/${base}.log 2>&1 || (cat ${fast_dir}/${base}.log && false)
    DEPENDS ${MARC_IDL_FILES}
    COMMENT "fastddsgen ${base}.idl")
  add_custom_command(
    OUTPUT ${cyc_dir}/${base}.h ${cyc_dir}/${base}.c
    COMMAND ${IDLC} -I ${CMAKE_CURRENT_SOURCE_DIR} -o ${cyc_dir} ${idl}
    DEPENDS ${MARC_IDL_FILES}
    COMMENT "idlc ${base}.idl")
  list(APPEND fast_type_srcs ${fast_dir}/${base}.cxx)
  list(APPEND fast_pubsub_srcs ${fast_dir}/${base}PubSubTypes.cxx)
  list(APPEND cyc_srcs ${cyc_dir}/${base}.c)
endforeach()

add_custom_command(
  OUTPUT ${gen}/marc/types/reflect_gen.hpp ${gen}/cyclone/cyclone_types_gen.cpp
         ${gen}/fastdds/fastdds_types_gen.cpp ${gen}/marc/types/idl_text.inc
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/gen/marc_idlgen.py --out ${gen}
          ${MARC_IDL_FILES}
  DEPENDS ${MARC_IDL_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/gen/marc_idlgen.py
  COMMENT "marc_idlgen: reflection and Cyclone converters")

# marc::types — fastddsgen's classes + reflection + generic algorithms (validate, JSON, ...).
add_library(marc_types
  ${fast_type_srcs}
  ${gen}/marc/types/reflect_gen.hpp
  src/types.cpp)
add_library(marc::types ALIAS marc_types)
# Installed (find_package(marc)): include/marc/types/*.hpp, and fastddsgen's class headers under
# include/marc/generated/fastdds (not include/fastdds, which is Fast DDS's own directory).
target_include_directories(marc_types PUBLIC $<BUILD_INTERFACE:${gen}> $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include> $<INSTALL_INTERFACE:include/marc/generated>)
target_link_libraries(marc_types PUBLIC fastcdr)
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(marc_types PUBLIC nlohmann_json::nlohmann_json)
target_compile_features(marc_types PUBLIC cxx_std_20)
marc_warn_sources(src/types.cpp)

# Sources the vendor backends compile (each backend owns its vendor-specific generated code).
add_custom_target(marc_idl_gen DEPENDS ${fast_pubsub_srcs} ${cyc_srcs} ${gen}/fastdds/fastdds_types_gen.cpp
                  ${gen}/cyclone/cyclone_types_gen.cpp ${gen}/marc/types/reflect_gen.hpp)
add_dependencies(marc_types marc_idl_gen)
set(MARC_GEN_DIR ${gen} PARENT_SCOPE)
set(MARC_FASTDDS_GEN_SRCS ${fast_pubsub_srcs} ${gen}/fastdds/fastdds_types_gen.cpp PARENT_SCOPE)
set(MARC_CYCLONE_GEN_SRCS ${cyc_srcs} ${gen}/cyclone/cyclone_types_gen.cpp PARENT_SCOPE)
