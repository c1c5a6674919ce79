sightline_add_test(occupancy_grid_test occupancy_grid_test.cc DEPS sightline::grid)
