sightline_add_test(smoother_test smoother_test.cc DEPS sightline::smoother GTest::gmock)
sightline_add_test(posegraph_benchmarks_test posegraph_benchmarks_test.cc DEPS sightline::smoother)
sightline_add_test(posegraph_cli_test posegraph_cli_test.cc DEPS sightline::cli sightline_cli_test_support)
sightline_add_test(run_log_smoother_test run_log_smoother_test.cc
                   DEPS sightline::smoother sightline::camnet sightline::sim sightline::io)
