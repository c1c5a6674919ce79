sightline_add_test(apriltag_detector_test detector_test.cc DEPS sightline::apriltag_frontend)
sightline_add_test(target_pose_test target_pose_test.cc DEPS sightline::apriltag_frontend sightline::sim)
