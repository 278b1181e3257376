add_executable(test_mesh test_mesh.cpp)
target_link_libraries(test_mesh PRIVATE handeye::mesh opencv_imgproc GTest::gtest_main)
handeye_warnings(test_mesh)
add_test(NAME mesh COMMAND test_mesh)

add_executable(test_meshvtk test_meshvtk.cpp)
target_link_libraries(test_meshvtk PRIVATE handeye::meshvtk handeye::mesh opencv_imgcodecs GTest::gtest_main)
handeye_warnings(test_meshvtk)
add_test(NAME meshvtk COMMAND test_meshvtk)

add_executable(test_meshstore test_meshstore.cpp)
target_link_libraries(test_meshstore PRIVATE handeye::project SQLite::SQLite3 GTest::gtest_main)
handeye_warnings(test_meshstore)
add_test(NAME meshstore COMMAND test_meshstore)
