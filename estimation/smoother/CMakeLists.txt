# Ceres pose-graph smoother (issue #5): problem builder over SE(2)/SE(3)
# poses, relative-pose, prior and corner-reprojection factors, chordal
# initialization, the g2o benchmark mode, the run-log batch smoother of the
# camera network and its cross-check against the EKF and a SLAM trajectory.
sightline_add_library(smoother
  SOURCES manifolds.cc factors.cc pose_graph.cc chordal.cc g2o_mode.cc run_log_smoother.cc
          crosscheck.cc
  DEPS sightline::geometry sightline::io sightline::sensors sightline::camnet sightline::rbpf
       Ceres::ceres Eigen3::Eigen)
