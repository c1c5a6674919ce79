# Exploration: candidate actions, information gain over the Belief interface,
# strategies, the Explorer decision API and the simulator loop (issue #6).
sightline_add_library(exploration
  SOURCES
    information_gain.cc
    candidates.cc
    strategies.cc
    explorer.cc
    exploration_loop.cc
  DEPS sightline::belief sightline::rbpf sightline::camnet sightline::planning sightline::sim
       sightline::graph_exploration)
