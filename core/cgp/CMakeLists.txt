# The function set, standalone (OpenCV only): the same two files are copied into exports.
add_library(handeye_cgp_runtime STATIC runtime/cgpruntime.cpp)
add_library(handeye::cgp_runtime ALIAS handeye_cgp_runtime)
target_include_directories(handeye_cgp_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/runtime)
target_link_libraries(handeye_cgp_runtime PUBLIC opencv_core
  PRIVATE opencv_imgproc opencv_video opencv_features2d)
handeye_warnings(handeye_cgp_runtime)

file(GLOB cgp_sources CONFIGURE_DEPENDS src/*.cpp)
handeye_add_library(cgp SOURCES ${cgp_sources}
  PUBLIC_LIBS handeye::common handeye::cgp_runtime handeye::imaging opencv_core Threads::Threads
  PRIVATE_LIBS opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
