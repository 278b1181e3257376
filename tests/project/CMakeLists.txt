# Tests of the project database (core/project). The test executable has its own main(): run as
# `test_project --sigkill-writer <file>` it is the child process of the SIGKILL test.
add_executable(test_project test_project.cpp)
target_link_libraries(test_project PRIVATE handeye::project GTest::gtest SQLite::SQLite3
                      opencv_core opencv_imgproc opencv_imgcodecs)
# The tests build old-schema files from the private migration steps.
target_include_directories(test_project PRIVATE ${PROJECT_SOURCE_DIR}/core/project/src)
handeye_warnings(test_project)
add_test(NAME test_project COMMAND test_project)
set_tests_properties(test_project PROPERTIES TIMEOUT 120)

if(HANDEYE_BUILD_BENCHMARKS)
  add_executable(bench_project bench_project.cpp)
  target_link_libraries(bench_project PRIVATE handeye::project benchmark::benchmark
                        opencv_core opencv_imgproc)
  handeye_warnings(bench_project)
endif()
