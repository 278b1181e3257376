# core/cgpmpi without mpirun: the dataset's bytes (what rank 0 sends the other ranks). Its
# messages and deadlines are tested under mpirun in plugins/evolution/tests/mpi.
if(TARGET handeye_cgpmpi)
  add_executable(test_cgpmpi test_cgpmpi.cpp)
  target_link_libraries(test_cgpmpi PRIVATE handeye::cgpmpi handeye::cgp GTest::gtest_main
                        opencv_core opencv_imgproc)
  handeye_warnings(test_cgpmpi)
  add_test(NAME test_cgpmpi COMMAND test_cgpmpi)
  set_tests_properties(test_cgpmpi PROPERTIES TIMEOUT 60)
endif()
