sightline_add_test(delaunay_test delaunay_test.cc DEPS sightline::graph_exploration)
    sightline_add_test(
        graph_world_test graph_world_test.cc DEPS sightline::graph_exploration sightline::io)
        sightline_add_test(
            meger_astar_test meger_astar_test.cc DEPS sightline::graph_exploration sightline::io)
            sightline_add_test(graph_strategies_test strategies_test.cc DEPS
                                   sightline::graph_exploration sightline::io)
