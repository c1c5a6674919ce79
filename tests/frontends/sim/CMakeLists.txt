sightline_add_test(simulator_test simulator_test.cc DEPS sightline::sim sightline::io)
sightline_add_test(world_gen_test world_gen_test.cc DEPS sightline::sim sightline::io)
sightline_add_test(render_test render_test.cc DEPS sightline::sim sightline::apriltag_frontend)
