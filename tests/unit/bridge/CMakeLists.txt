# marc::bridge's DDS-free parts: the well-known schema messages of `marc bridge --foxglove`.
marc_add_gtest(marc_unit_bridge LABEL unit
  SOURCES well_known_test.cpp
  LIBS marc::bridge)
