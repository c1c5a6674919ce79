# File formats. Each reader throws sightline::InputError naming file, line and
# problem; each writer is atomic (TextWriter). See README "Data formats".
sightline_add_library(io
  SOURCES
    text_io.cc
    carmen.cc
    tum.cc
    g2o.cc
    map_server.cc
    world_file.cc
    cameras_yaml.cc
    path_file.cc
    yaml_fields.cc
  DEPS sightline::geometry sightline::sensors ZLIB::ZLIB yaml-cpp)
