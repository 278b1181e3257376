# Labeler tests: logic (GoogleTest, no display; also the SIGKILL crash child) and the page
# (QtTest, offscreen).
add_executable(test_labeler_logic test_labeler_logic.cpp testproject.h)
target_link_libraries(test_labeler_logic PRIVATE handeye::labeler_logic handeye::demo GTest::gtest Qt6::Core
                      opencv_core opencv_imgproc opencv_imgcodecs)
handeye_warnings(test_labeler_logic)
add_test(NAME test_labeler_logic COMMAND test_labeler_logic)
set_tests_properties(test_labeler_logic PROPERTIES TIMEOUT 120)

add_executable(test_labeler_page test_labeler_page.cpp testproject.h)
target_link_libraries(test_labeler_page PRIVATE handeye::labeler_widget handeye::cgp handeye::test_support Qt6::Test Qt6::Widgets
                      opencv_core opencv_imgproc)
target_compile_definitions(test_labeler_page PRIVATE
  HANDEYE_SCREENSHOT_PATH="${PROJECT_SOURCE_DIR}/docs/screenshot-labeler.png")
set_target_properties(test_labeler_page PROPERTIES AUTOMOC ON)
handeye_warnings(test_labeler_page)
add_test(NAME test_labeler_page COMMAND test_labeler_page)
set_tests_properties(test_labeler_page PROPERTIES TIMEOUT 120 ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
