# AprilTag frontend: libapriltag detector wrapper and the joint PnP of the
# robot target with its covariance.
sightline_add_library(apriltag_frontend
  SOURCES detector.cc target_pose.cc
  DEPS sightline::geometry sightline::sensors apriltag::apriltag Ceres::ceres
       opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d)
