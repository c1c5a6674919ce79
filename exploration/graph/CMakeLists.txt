# Graph worlds and Meger et al. 2008's planner and strategies (issues #6, #7).
sightline_add_library(graph_exploration
  SOURCES delaunay.cc meger_astar.cc graph_world.cc graph_trial.cc strategies.cc meger2008_suite.cc
  DEPS sightline::camnet sightline::sim sightline::geometry sightline::belief)
