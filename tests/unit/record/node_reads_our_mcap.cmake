# ctest Record.NodeReadsOurMcap (cmake -P): npm ci the pinned reader tooling into WORK, write
# the files from C++, decode them with Node (@mcap/core, @foxglove/omgidl-serialization) and
# compare the values in C++. Any failing step fails the test with its output.
foreach(v NODE NPM SRC WORK FIXTURE)
  if(NOT ${v} OR ${v} MATCHES "NOTFOUND$")
    message(FATAL_ERROR "Record.NodeReadsOurMcap: ${v} not set/found (node and npm are needed: "
                        "scripts/setup installs nodejs npm when node is missing)")
  endif()
endforeach()

file(MAKE_DIRECTORY ${WORK}/files)
file(COPY ${SRC}/package.json ${SRC}/package-lock.json ${SRC}/mcap_common.mjs ${SRC}/read_mcap.mjs DESTINATION ${WORK})

# npm ci only when the lock file changed since the last successful install.
file(SHA256 ${SRC}/package-lock.json lock_hash)
set(stamp ${WORK}/node_modules/.marc-lock-sha256)
set(installed "")
if(EXISTS ${stamp})
  file(READ ${stamp} installed)
endif()
if(NOT installed STREQUAL lock_hash)
  message(STATUS "npm ci in ${WORK}")
  execute_process(COMMAND ${NPM} ci --no-audit --no-fund --ignore-scripts
                  WORKING_DIRECTORY ${WORK} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "Record.NodeReadsOurMcap: `npm ci` failed (exit ${rc}) in ${WORK}: the "
                        "npm registry (or a warm npm cache) is needed for this test.\n${out}\n${err}")
  endif()
  file(WRITE ${stamp} ${lock_hash})
endif()

execute_process(COMMAND ${FIXTURE} write ${WORK}/files RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "Record.NodeReadsOurMcap: writing the MCAP files failed (${rc}): ${err}")
endif()

execute_process(COMMAND ${NODE} ${WORK}/read_mcap.mjs ${WORK}/files/zstd.mcap
                        ${WORK}/files/lz4.mcap ${WORK}/files/none.mcap
                WORKING_DIRECTORY ${WORK} RESULT_VARIABLE rc
                OUTPUT_FILE ${WORK}/node_output.json ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "Record.NodeReadsOurMcap: node could not read our files (${rc}):\n${err}")
endif()

execute_process(COMMAND ${FIXTURE} check ${WORK}/node_output.json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "Record.NodeReadsOurMcap: values differ (${WORK}/node_output.json):\n${err}")
endif()
