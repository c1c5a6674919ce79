sightline_add_test(camnet_test camnet_test.cc DEPS sightline::camnet)
sightline_add_test(camnet_consistency_test consistency_test.cc
                   DEPS sightline::camnet sightline::sim sightline::io)
