marc_add_gtest(marc_unit_plant LABEL unit
  SOURCES
    test_rover.cpp
    test_faults_sensors.cpp
    test_estimator.cpp
    test_action_filter.cpp
    test_closed_loop.cpp
  LIBS marc::plant marc_test_alloc)
