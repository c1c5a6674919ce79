sightline_add_library(sensors
  SOURCES robot_model.cc run_log.cc
  DEPS sightline::geometry)
