# The command-line tool. Config and file parsing happen at this edge; the
# command implementations are a library so tests can drive them in-process.
sightline_add_library(cli
  SOURCES
    command.cc
    progress.cc
    cmd_simulate.cc
    cmd_world.cc
    cmd_check.cc
    cmd_slam.cc
    cmd_eval.cc
    cmd_calibrate.cc
    cmd_detect.cc
    cmd_intrinsics.cc
    cmd_posegraph.cc
    cmd_crosscheck.cc
    cmd_explore.cc
    backend.cc
    cmd_backend.cc
    cmd_report.cc
    cmd_report_explore.cc
    report_common.cc
  DEPS sightline::io sightline::eval sightline::sim sightline::rbpf sightline::camnet sightline::apriltag_frontend sightline::calibration sightline::smoother sightline::laser_graph yaml-cpp CLI11::CLI11 nlohmann_json::nlohmann_json
       $<TARGET_NAME_IF_EXISTS:sightline_planning> $<TARGET_NAME_IF_EXISTS:sightline_graph_exploration>
       $<TARGET_NAME_IF_EXISTS:sightline_exploration>)
add_executable(sightline main.cc)
target_link_libraries(sightline PRIVATE sightline::cli)
