include(GoogleTest)
add_library(sightline_test_support STATIC support/test_support.cc)
target_link_libraries(sightline_test_support PUBLIC sightline_options sightline::geometry
                      GTest::gtest)

add_subdirectory(estimation/geometry)
add_subdirectory(estimation/grid)
add_subdirectory(estimation/rbpf)
add_subdirectory(frontends/io)
add_subdirectory(frontends/sim)
add_subdirectory(tools)
