# GoogleTest on the evolution logic with temporary projects (no display, no host binary).
add_executable(test_evolution_logic test_evolution_logic.cpp)
target_link_libraries(test_evolution_logic PRIVATE handeye::test_support handeye::evolution_logic handeye::demo
  handeye::project handeye::cgp handeye::imaging nlohmann_json::nlohmann_json GTest::gtest_main
  opencv_core opencv_imgproc)
handeye_warnings(test_evolution_logic)
add_test(NAME test_evolution_logic COMMAND test_evolution_logic)
set_tests_properties(test_evolution_logic PROPERTIES TIMEOUT 300)
