# Header-only: the interface both filters implement and exploration uses.
add_library(sightline_belief INTERFACE)
add_library(sightline::belief ALIAS sightline_belief)
target_link_libraries(sightline_belief INTERFACE sightline::geometry)
