# End-to-end tests of `handeye evolve ...`: the real binary with the real plugin, temp projects.
if(TARGET handeye)
  add_executable(test_evolution_cli test_evolution_cli.cpp)
  target_link_libraries(test_evolution_cli PRIVATE handeye::test_support handeye::project handeye::demo handeye::cgp
    handeye::imaging nlohmann_json::nlohmann_json GTest::gtest Qt6::Core opencv_core opencv_imgproc
    opencv_imgcodecs)
  target_compile_definitions(test_evolution_cli PRIVATE
    HANDEYE_BIN="$<TARGET_FILE:handeye>")
  add_dependencies(test_evolution_cli handeye evolution)
  handeye_warnings(test_evolution_cli)
  add_test(NAME test_evolution_cli COMMAND test_evolution_cli)
  set_tests_properties(test_evolution_cli PROPERTIES TIMEOUT 600
    ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
endif()
