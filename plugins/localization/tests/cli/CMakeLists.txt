# End-to-end tests of `handeye locate ...`: the real binary with the real plugin, temp projects.
if(TARGET handeye)
  add_executable(test_localization_cli test_localization_cli.cpp)
  target_link_libraries(test_localization_cli PRIVATE handeye::test_support handeye::project handeye::localize
    handeye::localize_store nlohmann_json::nlohmann_json GTest::gtest Qt6::Core opencv_core
    opencv_imgcodecs)
  find_package(OpenCV 4 REQUIRED COMPONENTS dnn)
  target_link_libraries(test_localization_cli PRIVATE opencv_dnn)
  target_compile_definitions(test_localization_cli PRIVATE HANDEYE_BIN="$<TARGET_FILE:handeye>")
  add_dependencies(test_localization_cli handeye localization)
  handeye_warnings(test_localization_cli)
  add_test(NAME test_localization_cli COMMAND test_localization_cli)
  set_tests_properties(test_localization_cli PROPERTIES TIMEOUT 300 ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
endif()
