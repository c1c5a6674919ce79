sightline_add_test(motion_model_test motion_model_test.cc DEPS sightline::rbpf)
sightline_add_test(scan_matcher_test scan_matcher_test.cc DEPS sightline::rbpf sightline::sim)
sightline_add_test(rbpf_test rbpf_test.cc DEPS sightline::rbpf sightline::sim sightline::io)
