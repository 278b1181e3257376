# Tests of genome (JSON, activeNodes, runFilter), export, apply and graph.
add_executable(test_cgp_export
  test_genome.cpp test_apply.cpp test_graph.cpp test_export.cpp test_export_build.cpp)
target_link_libraries(test_cgp_export PRIVATE handeye::cgp handeye::demo handeye::test_support GTest::gtest_main
  opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
target_compile_definitions(test_cgp_export PRIVATE
  HANDEYE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../.."
  HANDEYE_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/work"
  HANDEYE_CMAKE_COMMAND="${CMAKE_COMMAND}"
  HANDEYE_CXX_COMPILER="${CMAKE_CXX_COMPILER}")
handeye_warnings(test_cgp_export)

add_test(NAME cgp_export COMMAND test_cgp_export --gtest_filter=-ExportBuild.*)
# Configures, builds and runs three exports with CMake: minutes on a loaded 2-core machine.
add_test(NAME cgp_export_build COMMAND test_cgp_export --gtest_filter=ExportBuild.*)
set_tests_properties(cgp_export_build PROPERTIES TIMEOUT 600 LABELS slow)
