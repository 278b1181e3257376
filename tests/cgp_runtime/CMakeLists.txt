# Tests of the CGP-IP function set (core/cgp/runtime), against resources/cgp-functions.tsv.
add_executable(test_cgp_runtime test_cgp_runtime.cpp)
target_link_libraries(test_cgp_runtime PRIVATE handeye::cgp_runtime GTest::gtest_main
                      opencv_core opencv_imgproc Threads::Threads)
target_compile_definitions(test_cgp_runtime PRIVATE HANDEYE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
handeye_warnings(test_cgp_runtime)
add_test(NAME test_cgp_runtime COMMAND test_cgp_runtime)
set_tests_properties(test_cgp_runtime PROPERTIES TIMEOUT 120)
