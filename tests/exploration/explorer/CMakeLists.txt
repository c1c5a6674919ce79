sightline_add_test(scenarios_test scenarios_test.cc DEPS sightline::exploration sightline::io)
