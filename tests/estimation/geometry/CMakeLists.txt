sightline_add_test(geometry_test geometry_test.cc DEPS sightline::geometry opencv_core opencv_calib3d)
