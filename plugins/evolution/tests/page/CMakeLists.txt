# Evolution page tests (QtTest, offscreen): the real EvolutionPage on temporary demo projects,
# a run started from the page and a run of the real `handeye evolve run` in another process.
add_executable(test_evolution_page test_evolution_page.cpp)
target_link_libraries(test_evolution_page PRIVATE handeye::evolution_widget handeye::demo handeye::project
                      Qt6::Test Qt6::Widgets Qt6::Charts opencv_core opencv_imgproc)
target_compile_definitions(test_evolution_page PRIVATE HANDEYE_BIN="$<TARGET_FILE:handeye>")
set_target_properties(test_evolution_page PROPERTIES AUTOMOC ON)
handeye_warnings(test_evolution_page)
# The process test starts the host binary with its plugins.
add_dependencies(test_evolution_page handeye evolution)
add_test(NAME test_evolution_page COMMAND test_evolution_page)
set_tests_properties(test_evolution_page PROPERTIES TIMEOUT 120 ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
