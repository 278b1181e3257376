# Header-only helpers shared by the end-to-end tests of the plugins: temporary folders, running
# the real handeye binary (or mpirun) and a copy of the demo project per test.
add_library(handeye_test_support INTERFACE)
add_library(handeye::test_support ALIAS handeye_test_support)
target_include_directories(handeye_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(handeye_test_support INTERFACE Qt6::Core GTest::gtest)
