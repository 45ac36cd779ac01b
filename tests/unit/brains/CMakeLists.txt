# Unit tests of the agents' brains (no DDS). DWT golden values come from PyWavelets, run at
# build time with Debian's python3 (python3-pywt); the pyenv python3 on PATH has no pywt.
find_program(MARC_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
set(_golden ${CMAKE_CURRENT_BINARY_DIR}/pywt_golden.txt)
add_custom_command(
  OUTPUT ${_golden}
  COMMAND ${MARC_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/gen_pywt_golden.py ${_golden}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gen_pywt_golden.py
  COMMENT "PyWavelets golden values for the DWT tests"
  VERBATIM)
add_custom_target(marc_brains_pywt_golden DEPENDS ${_golden})

marc_add_gtest(marc_unit_brains LABEL unit
  SOURCES
    wavelet_test.cpp
    fuzzy_art_test.cpp
    monitor_test.cpp
    policy_test.cpp
    trainer_test.cpp
    online_learning_test.cpp
    planner_test.cpp
    memory_store_test.cpp
  LIBS marc::brains marc_test_alloc)
add_dependencies(marc_unit_brains marc_brains_pywt_golden)
target_compile_definitions(marc_unit_brains PRIVATE MARC_PYWT_GOLDEN="${_golden}")
