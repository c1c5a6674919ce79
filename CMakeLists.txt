cmake_minimum_required(VERSION 3.22)
project(sightline VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Uncertainty-aware exploration: RBPF grid SLAM + camera-network calibration")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(SIGHTLINE_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(SIGHTLINE_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SIGHTLINE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SIGHTLINE_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
set(SIGHTLINE_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data" CACHE PATH "Shipped data folder")

# Dependencies: Debian 12 packages (scripts/install-deps.sh installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(apriltag 3.3 REQUIRED)
find_package(yaml-cpp 0.7 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
include(cmake/FindSuiteSparseCholmod.cmake)
if(SIGHTLINE_BUILD_TESTS)
  find_package(GTest 1.12 REQUIRED)
endif()
if(SIGHTLINE_BUILD_BENCHMARKS)
  find_package(benchmark 1.7 REQUIRED)
endif()
message(STATUS "Sightline deps: Eigen ${Eigen3_VERSION}, Ceres ${Ceres_VERSION}, OpenCV ${OpenCV_VERSION}, "
               "apriltag ${apriltag_VERSION}, SuiteSparse ${SUITESPARSE_VERSION}, yaml-cpp ${yaml-cpp_VERSION}, "
               "nlohmann_json ${nlohmann_json_VERSION}, CLI11 ${CLI11_VERSION}")

include(cmake/SightlineHelpers.cmake)
if(SIGHTLINE_BUILD_TESTS)
  enable_testing()
endif()

# Components: arrows only point right (frontends -> estimation -> exploration);
# estimation/geometry is the shared vocabulary every component may use.
add_subdirectory(estimation/geometry)
add_subdirectory(frontends/sensors)
add_subdirectory(frontends/io)
add_subdirectory(frontends/sim)
add_subdirectory(tools)
if(SIGHTLINE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
