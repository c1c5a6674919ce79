sightline_add_test(cli_test cli_test.cc DEPS sightline::cli)
