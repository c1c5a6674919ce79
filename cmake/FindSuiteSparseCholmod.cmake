# SuiteSparse ships no CMake config on Debian 12: find CHOLMOD (the sparse
# Cholesky Ceres uses) and read the SuiteSparse version from its header.
find_path(SUITESPARSE_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(SUITESPARSE_CHOLMOD_LIBRARY cholmod REQUIRED)
file(STRINGS "${SUITESPARSE_INCLUDE_DIR}/SuiteSparse_config.h" _ss_version_lines
     REGEX "#define SUITESPARSE_(MAIN|SUB)_VERSION")
string(REGEX REPLACE ".*MAIN_VERSION[ \t]+([0-9]+).*" "\\1" _ss_major "${_ss_version_lines}")
string(REGEX REPLACE ".*SUB_VERSION[ \t]+([0-9]+).*" "\\1" _ss_minor "${_ss_version_lines}")
set(SUITESPARSE_VERSION "${_ss_major}.${_ss_minor}")
if(NOT TARGET SuiteSparse::cholmod)
  add_library(SuiteSparse::cholmod UNKNOWN IMPORTED)
  set_target_properties(SuiteSparse::cholmod PROPERTIES
    IMPORTED_LOCATION "${SUITESPARSE_CHOLMOD_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${SUITESPARSE_INCLUDE_DIR}")
endif()
