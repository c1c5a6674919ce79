add_subdirectory(sightline)
if(SIGHTLINE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
