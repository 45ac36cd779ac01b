# One folder per room; each builds its own GoogleTest binary labelled `unit`.
foreach(area plant brains bus)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
