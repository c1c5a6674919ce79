sightline_add_test(intrinsics_test intrinsics_test.cc DEPS sightline::calibration sightline::sim)
