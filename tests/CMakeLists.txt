include(GoogleTest)
add_library(sightline_test_support STATIC support/test_support.cc)
target_link_libraries(sightline_test_support PUBLIC sightline_options sightline::geometry
                      GTest::gtest)
# Runs the CLI in-process for the command tests.
add_library(sightline_cli_test_support STATIC support/cli_runner.cc)
target_link_libraries(sightline_cli_test_support PUBLIC sightline_options sightline::cli)

add_subdirectory(estimation/geometry)
add_subdirectory(estimation/grid)
add_subdirectory(estimation/rbpf)
add_subdirectory(estimation/camnet)
add_subdirectory(estimation/smoother)
add_subdirectory(frontends/apriltag)
add_subdirectory(frontends/calibration)
add_subdirectory(frontends/io)
add_subdirectory(frontends/sim)
add_subdirectory(tools)
