sightline_add_library(grid
  SOURCES occupancy_grid.cc
  DEPS sightline::geometry)
