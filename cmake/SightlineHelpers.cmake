# Common compile options for every Sightline target.
add_library(sightline_options INTERFACE)
target_compile_options(sightline_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wno-unused-parameter)
if(SIGHTLINE_WARNINGS_AS_ERRORS)
  target_compile_options(sightline_options INTERFACE -Werror)
endif()
if(SIGHTLINE_SANITIZE)
  target_compile_options(sightline_options INTERFACE -fsanitize=address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(sightline_options INTERFACE -fsanitize=address,undefined)
endif()
target_include_directories(sightline_options INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_definitions(sightline_options INTERFACE
  SIGHTLINE_VERSION="${PROJECT_VERSION}")

# sightline_add_library(<name> SOURCES ... DEPS ...): one component = one target,
# named sightline_<name>, aliased sightline::<name>.
function(sightline_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(sightline_${name} STATIC ${ARG_SOURCES})
  add_library(sightline::${name} ALIAS sightline_${name})
  target_link_libraries(sightline_${name} PUBLIC sightline_options ${ARG_DEPS})
  set_target_properties(sightline_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# sightline_add_test(<name> <source> [DEPS ...]): one gtest binary, registered
# with ctest test by test (gtest_discover_tests); runs from the source root so
# tests can read data/.
function(sightline_add_test name source)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE sightline_options sightline_test_support ${ARG_DEPS}
                        GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} TEST_PREFIX "${name}."
                       PROPERTIES ENVIRONMENT "SIGHTLINE_DATA_DIR=${SIGHTLINE_DATA_DIR}"
                       DISCOVERY_TIMEOUT 60)
endfunction()
