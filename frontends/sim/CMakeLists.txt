sightline_add_library(sim
  SOURCES simulator.cc world_gen.cc
  DEPS sightline::geometry sightline::sensors)
