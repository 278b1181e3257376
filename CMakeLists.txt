cmake_minimum_required(VERSION 3.25)
# C is enabled because VTK's Debian config (mesh plugin, later) needs MPI::MPI_C.
project(handeye VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

include(CTest)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(handeye)

# Explicit components only: Debian's highgui / cvv / ccalib link Qt5 (DESIGN.md pitfalls).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video features2d calib3d)
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

# HANDEYE_BUILD_FUZZERS: the libFuzzer targets of fuzz/ and the core libraries they need, nothing
# else (no Qt, no app, no tests). Use the `fuzz` preset (clang, its own build-fuzz/ folder).
option(HANDEYE_BUILD_FUZZERS "Build only the libFuzzer targets under fuzz/ (needs clang)" OFF)
if(HANDEYE_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HANDEYE_BUILD_FUZZERS needs clang for libFuzzer (found "
            "${CMAKE_CXX_COMPILER_ID}); configure with `cmake --preset fuzz`")
  endif()
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_subdirectory(core)
  add_subdirectory(fuzz)
  return()
endif()

find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui Widgets Charts Svg SvgWidgets Test Concurrent)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
endif()
option(HANDEYE_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
if(HANDEYE_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Output layout: binaries in bin/, plugins in lib/handeye/plugins (found relative to the executable).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(HANDEYE_PLUGIN_OUTPUT_DIR ${CMAKE_BINARY_DIR}/lib/handeye/plugins)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

add_subdirectory(core)
# core/interchange (import / export) until core/CMakeLists.txt adds it itself.
if(NOT TARGET handeye_interchange AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/core/interchange/CMakeLists.txt)
  add_subdirectory(core/interchange)
endif()
add_subdirectory(projects)
add_subdirectory(app)
option(HANDEYE_BUILD_PLUGINS "Build the plugins under plugins/" ON)
if(BUILD_TESTING)
  add_subdirectory(tests/support)  # before the plugins: their tests use it
endif()
if(HANDEYE_BUILD_PLUGINS)
  add_subdirectory(plugins)
endif()
# HANDEYE_HOST_TESTS_ONLY: configure only the host's own tests (tests/test_plugins, tests/app),
# handy while other test folders are being written.
option(HANDEYE_HOST_TESTS_ONLY "Only the host's tests (tests/test_plugins, tests/app)" OFF)
if(BUILD_TESTING AND HANDEYE_HOST_TESTS_ONLY)
  add_subdirectory(tests/test_plugins)
  add_subdirectory(tests/app)
elseif(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(HANDEYE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
