add_executable(test_demo test_demo.cpp)
target_link_libraries(test_demo PRIVATE handeye::demo handeye::project handeye::imaging
  opencv_imgproc GTest::gtest_main)
handeye_warnings(test_demo)
add_test(NAME demo COMMAND test_demo)
