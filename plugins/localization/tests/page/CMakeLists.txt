# Localization page tests (QtTest, offscreen): the real page on a temporary simulated project.
if(TARGET handeye_localization_widget)
  add_executable(test_localization_page test_localization_page.cpp)
  target_link_libraries(test_localization_page PRIVATE handeye::localization_widget handeye::project
                        handeye::localize_store Qt6::Test Qt6::Widgets Qt6::Charts opencv_core)
  set_target_properties(test_localization_page PROPERTIES AUTOMOC ON)
  handeye_warnings(test_localization_page)
  add_test(NAME test_localization_page COMMAND test_localization_page)
  set_tests_properties(test_localization_page PROPERTIES TIMEOUT 120 ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
endif()
