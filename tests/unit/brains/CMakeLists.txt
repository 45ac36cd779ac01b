# Unit tests of the agents' brains (no DDS).
#
# DWT golden values come from PyWavelets in the test setup: the ctest fixture test
# brains.pywt_golden (FIXTURES_SETUP pywt_golden) runs gen_pywt_golden.py with Debian's python3
# (python3-pywt; the pyenv python3 on PATH has no pywt) and writes pywt_golden.txt into this
# build dir; the wavelet tests (marc_unit_brains_wavelet) require the fixture and read the file
# at run time (a missing file fails them naming it). `ctest -R Wavelet` runs the setup first.
find_program(MARC_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
set(_golden ${CMAKE_CURRENT_BINARY_DIR}/pywt_golden.txt)
add_test(NAME brains.pywt_golden
         COMMAND ${MARC_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/gen_pywt_golden.py ${_golden})
set_tests_properties(brains.pywt_golden PROPERTIES FIXTURES_SETUP pywt_golden LABELS unit TIMEOUT 60 PROCESSORS 3)

marc_add_gtest(marc_unit_brains_wavelet LABEL unit
  SOURCES wavelet_test.cpp
  LIBS marc::brains marc_test_alloc
  PROPERTIES FIXTURES_REQUIRED pywt_golden)
target_compile_definitions(marc_unit_brains_wavelet PRIVATE MARC_PYWT_GOLDEN="${_golden}")

find_package(SQLite3 REQUIRED)  # memory_store_test edits rows by hand
marc_add_gtest(marc_unit_brains LABEL unit
  SOURCES
    fuzzy_art_test.cpp
    monitor_test.cpp
    policy_test.cpp
    trainer_test.cpp
    online_learning_test.cpp
    episodic_search_test.cpp
    planner_test.cpp
    planner_ft_test.cpp
    write_ahead_test.cpp
    memory_store_test.cpp
  LIBS marc::brains marc_test_alloc SQLite::SQLite3)
