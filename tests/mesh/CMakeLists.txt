add_executable(test_mesh test_mesh.cpp)
target_link_libraries(test_mesh PRIVATE handeye::mesh handeye::test_support nlohmann_json::nlohmann_json opencv_imgproc
                      GTest::gtest_main)
handeye_warnings(test_mesh)
add_test(NAME mesh COMMAND test_mesh)

add_executable(test_meshvtk test_meshvtk.cpp)
find_package(X11 REQUIRED)
target_link_libraries(test_meshvtk PRIVATE handeye::meshvtk handeye::mesh opencv_imgcodecs X11::X11 GTest::gtest_main)
handeye_warnings(test_meshvtk)
add_test(NAME meshvtk COMMAND test_meshvtk)

add_executable(test_meshstore test_meshstore.cpp)
target_link_libraries(test_meshstore PRIVATE handeye::project SQLite::SQLite3 GTest::gtest_main)
handeye_warnings(test_meshstore)
add_test(NAME meshstore COMMAND test_meshstore)
