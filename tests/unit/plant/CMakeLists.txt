marc_add_gtest(marc_unit_plant LABEL unit
  SOURCES
    test_rover.cpp
    test_faults_sensors.cpp
    test_estimator.cpp
    test_action_filter.cpp
    test_closed_loop.cpp
    test_navigator.cpp
    test_kp_tracking.cpp
    test_tracking.cpp
  LIBS marc::plant marc_test_alloc)
