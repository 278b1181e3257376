# End-to-end tests of `handeye mesh ...`: the real binary with the real plugin, temp projects.
if(TARGET handeye)
  add_executable(test_mesh_cli test_mesh_cli.cpp)
  target_link_libraries(test_mesh_cli PRIVATE handeye::project handeye::mesh handeye::meshvtk
    nlohmann_json::nlohmann_json GTest::gtest_main Qt6::Core opencv_core opencv_imgcodecs opencv_imgproc)
  target_compile_definitions(test_mesh_cli PRIVATE HANDEYE_BIN="$<TARGET_FILE:handeye>")
  add_dependencies(test_mesh_cli handeye mesh)
  handeye_warnings(test_mesh_cli)
  add_test(NAME test_mesh_cli COMMAND test_mesh_cli)
  set_tests_properties(test_mesh_cli PROPERTIES TIMEOUT 300 ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
endif()
