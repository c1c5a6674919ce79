sightline_add_library(sim
  SOURCES simulator.cc world_gen.cc render.cc
  DEPS sightline::geometry sightline::sensors opencv_core opencv_imgproc opencv_imgcodecs)
