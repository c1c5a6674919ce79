add_subdirectory(sightline)
