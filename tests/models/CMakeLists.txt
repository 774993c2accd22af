coopnav_add_gtest(NAME test_models
  SOURCES test_unicycle.cpp test_measurement_models.cpp test_random.cpp test_sensor_data.cpp
  LIBS coopnav_models)
