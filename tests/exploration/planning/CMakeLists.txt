# planning_fixtures.h (shared by these tests) reads maps and simulates drives.
foreach(name costmap_test grid_planner_test frontiers_test unreachable_goals_test)
  sightline_add_test(${name} ${name}.cc DEPS sightline::planning sightline::io sightline::sim)
endforeach()
