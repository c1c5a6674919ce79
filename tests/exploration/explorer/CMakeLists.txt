sightline_add_test(scenarios_test scenarios_test.cc DEPS sightline::exploration sightline::io)
sightline_add_test(explorer_test explorer_test.cc DEPS sightline::exploration sightline::io)
sightline_add_test(strategies_test strategies_test.cc DEPS sightline::exploration)
