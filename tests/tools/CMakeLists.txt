sightline_add_test(cli_test cli_test.cc DEPS sightline::cli)
sightline_add_test(eval_test eval_test.cc DEPS sightline::eval)
