# Ceres pose-graph smoother (issue #5): problem builder over SE(2)/SE(3)
# poses, relative-pose, prior and corner-reprojection factors, chordal
# initialization and the g2o benchmark mode.
sightline_add_library(smoother
  SOURCES manifolds.cc factors.cc pose_graph.cc chordal.cc g2o_mode.cc
  DEPS sightline::geometry sightline::io Ceres::ceres Eigen3::Eigen)
