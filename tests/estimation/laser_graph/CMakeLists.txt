sightline_add_test(laser_graph_test laser_graph_test.cc
                   DEPS sightline::laser_graph sightline::sim sightline::io)
