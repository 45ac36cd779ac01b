# services/: the bus layer and its vendor backends, the agents' brains (plain libraries, no DDS),
# `marc train` (plant + brains, no DDS), the processes, and the `marc` CLI.
set(_dirs base)  # marc::base: Status and MARC_CHECK, for every library (plant/ too)
if(MARC_BUILD_LIBS)
  list(APPEND _dirs brains train)
  if(MARC_BUILD_RECORD)
    list(APPEND _dirs record)  # MCAP files (no DDS)
  endif()
endif()
if(MARC_BUILD_DDS)
  list(APPEND _dirs bus)
  if(MARC_BUILD_LIBS)
    if(MARC_BUILD_RECORD)
      list(APPEND _dirs record/live bridge)  # Recorder and Player: the bus into MCAP files and back; marc bridge
    endif()
    list(APPEND _dirs security apps launch marc)  # the processes and the CLI wrap the plain libraries
  endif()
endif()
foreach(dir ${_dirs})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
