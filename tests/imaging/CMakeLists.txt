add_executable(test_imaging test_imaging.cpp)
target_link_libraries(test_imaging PRIVATE handeye::imaging handeye::cgp_runtime handeye::test_support
  opencv_imgproc opencv_imgcodecs GTest::gtest_main)
handeye_warnings(test_imaging)
add_test(NAME imaging COMMAND test_imaging)
