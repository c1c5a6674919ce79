sightline_add_test(cli_test cli_test.cc DEPS sightline::cli sightline_cli_test_support)
sightline_add_test(eval_test eval_test.cc DEPS sightline::eval)
sightline_add_test(cli_calibrate_test cli_calibrate_test.cc DEPS sightline::cli sightline::io sightline_cli_test_support)
sightline_add_test(cli_vision_test cli_vision_test.cc DEPS sightline::cli sightline_cli_test_support)
