# Google Benchmark targets; `make bench` runs them and keeps the results in
# tools/bench/results/ (never timed assertions in unit tests: STYLE.md 9).
add_executable(bench_io bench_io.cc)
target_link_libraries(bench_io PRIVATE sightline::io benchmark::benchmark)
target_compile_definitions(bench_io PRIVATE SIGHTLINE_DATA_DIR="${SIGHTLINE_DATA_DIR}")
add_executable(bench_sim bench_sim.cc)
target_link_libraries(bench_sim PRIVATE sightline::sim sightline::io benchmark::benchmark)
target_compile_definitions(bench_sim PRIVATE SIGHTLINE_DATA_DIR="${SIGHTLINE_DATA_DIR}")
add_executable(bench_grid bench_grid.cc)
target_link_libraries(bench_grid PRIVATE sightline::grid benchmark::benchmark)
add_executable(bench_explore bench_explore.cc)
target_link_libraries(bench_explore PRIVATE sightline::exploration sightline::io benchmark::benchmark)
target_compile_definitions(bench_explore PRIVATE SIGHTLINE_DATA_DIR="${SIGHTLINE_DATA_DIR}")
add_executable(bench_planning bench_planning.cc)
target_link_libraries(bench_planning PRIVATE sightline::planning sightline::sim sightline::io
                      benchmark::benchmark)
target_compile_definitions(bench_planning PRIVATE SIGHTLINE_DATA_DIR="${SIGHTLINE_DATA_DIR}")
# Offline evaluation of the laser pose-graph back end on finished explore
# runs (not a Google Benchmark; see the file comment).
add_executable(laser_graph_replay laser_graph_replay.cc)
target_link_libraries(laser_graph_replay PRIVATE sightline::laser_graph sightline::exploration
                      sightline::sim sightline::io nlohmann_json::nlohmann_json)
