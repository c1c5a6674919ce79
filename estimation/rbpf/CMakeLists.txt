sightline_add_library(rbpf
  SOURCES motion_model.cc scan_matcher.cc rbpf.cc
  DEPS sightline::grid sightline::belief sightline::sensors Threads::Threads)
