# Grid path planning for exploration: cost map with robot inflation, A* and
# Dijkstra cost fields, path smoothing, frontiers, unreachable-goal memory.
sightline_add_library(planning
  SOURCES costmap.cc grid_planner.cc frontiers.cc unreachable_goals.cc
  DEPS sightline::grid sightline::belief)
