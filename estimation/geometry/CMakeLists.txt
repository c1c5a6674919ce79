sightline_add_library(geometry
  SOURCES pose2.cc pose3.cc random.cc error.cc occupancy_map.cc statistics.cc
  DEPS Eigen3::Eigen)
