#Pose - graph back end over the RBPF's laser keyframes (issue #6): sequential
#edges from the filter, loop closures by correlative scan matching against
#submaps, solved by the Ceres smoother.
sightline_add_library(laser_graph SOURCES laser_graph.cc DEPS
                          sightline::geometry sightline::grid sightline::rbpf sightline::smoother
                              sightline::sensors Threads::Threads Eigen3::Eigen)
