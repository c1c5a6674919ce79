# Accuracy metrics for estimated trajectories (Kümmerle et al. 2009 relations).
sightline_add_library(eval SOURCES relations.cc DEPS sightline::io)
