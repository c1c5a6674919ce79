# The camera-network EKF (Meger, Rekleitis & Dudek 2008): robot SE(2) pose +
# the SE(3) pose of every camera, updated from tag-corner pixels.
sightline_add_library(camnet
  SOURCES corner_model.cc pose_solver.cc chi_square.cc camera_network_ekf.cc run_log_filter.cc
  DEPS sightline::geometry sightline::belief sightline::sensors sightline::rbpf)
