# Tests of the CGP-IP evolution engine: dataset checks, fast evaluator vs. plain runFilter,
# island determinism, resume, stop rules, a tiny real evolution.
add_executable(test_cgp_engine test_cgp_engine.cpp)
target_link_libraries(test_cgp_engine PRIVATE handeye::cgp handeye::imaging GTest::gtest_main
                      opencv_core opencv_imgproc Threads::Threads)
handeye_warnings(test_cgp_engine)
add_test(NAME test_cgp_engine COMMAND test_cgp_engine)
set_tests_properties(test_cgp_engine PROPERTIES TIMEOUT 120)

# The island model over processes (IslandTransport, issue #12), with threads for processes.
add_executable(test_cgp_transport test_cgp_transport.cpp)
target_link_libraries(test_cgp_transport PRIVATE handeye::cgp handeye::imaging GTest::gtest_main
                      nlohmann_json::nlohmann_json opencv_core opencv_imgproc Threads::Threads)
handeye_warnings(test_cgp_transport)
add_test(NAME test_cgp_transport COMMAND test_cgp_transport)
set_tests_properties(test_cgp_transport PROPERTIES TIMEOUT 120)
