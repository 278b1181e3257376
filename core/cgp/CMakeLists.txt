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

# The runtime's two files, embedded byte for byte so that exportFilter() works from an installed
# binary (no source tree needed). Regenerated whenever either file changes.
set(cgp_embedded ${CMAKE_CURRENT_BINARY_DIR}/embeddedruntime.cpp)
add_custom_command(OUTPUT ${cgp_embedded}
  COMMAND ${CMAKE_COMMAND} -DOUT=${cgp_embedded}
          -DHEADER=${CMAKE_CURRENT_SOURCE_DIR}/runtime/cgpruntime.h
          -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/runtime/cgpruntime.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/../../resources/export/embed.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/runtime/cgpruntime.h
          ${CMAKE_CURRENT_SOURCE_DIR}/runtime/cgpruntime.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/../../resources/export/embed.cmake
  COMMENT "Embedding the CGP runtime for exports"
  VERBATIM)
target_sources(handeye_cgp PRIVATE ${cgp_embedded})
