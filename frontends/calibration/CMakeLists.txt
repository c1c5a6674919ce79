# Intrinsic camera calibration with OpenCV from chessboard views or views of
# the AprilTag robot target.
sightline_add_library(calibration
  SOURCES intrinsics.cc run_log_images.cc
  DEPS sightline::geometry sightline::sensors sightline::apriltag_frontend
       opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d)
