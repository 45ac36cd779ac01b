# Unit tests of `marc train` (plant + brains in-process, no DDS). The trained-controller test
# trains once (~10 s in Release); gnuplot (gnuplot-nox) is optional: the PNG test skips without.
marc_add_gtest(marc_unit_train LABEL unit
  SOURCES
    plant_environment_test.cpp
    monitor_plant_test.cpp
    monitored_task_test.cpp
    train_test.cpp
  LIBS marc::train marc_test_alloc
  TIMEOUT 300)
