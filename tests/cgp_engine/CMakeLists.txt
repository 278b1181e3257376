# Tests of the CGP-IP evolution engine: dataset checks, fast evaluator vs. plain runFilter,
# island determinism, resume, stop rules, a tiny real evolution.
add_executable(test_cgp_engine test_cgp_engine.cpp)
target_link_libraries(test_cgp_engine PRIVATE handeye::cgp handeye::imaging GTest::gtest_main
                      opencv_core opencv_imgproc Threads::Threads)
handeye_warnings(test_cgp_engine)
add_test(NAME test_cgp_engine COMMAND test_cgp_engine)
set_tests_properties(test_cgp_engine PROPERTIES TIMEOUT 120)
