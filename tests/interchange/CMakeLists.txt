add_executable(test_interchange test_interchange.cpp)
target_link_libraries(test_interchange PRIVATE handeye::interchange handeye::project
  handeye::imaging handeye::test_support nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs GTest::gtest_main)
handeye_warnings(test_interchange)
add_test(NAME interchange COMMAND test_interchange)
