# The localization plugin: headless logic (datasets, training, evaluation, export, capture), the
# page (widget/) and the loadable module.
file(GLOB localization_logic_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/logic/*.cpp)
file(GLOB localization_widget_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/widget/*.cpp)

set(localization_widget_args)
if(localization_widget_sources)
  set(localization_widget_args WIDGET ${localization_widget_sources}
      WIDGET_LIBS Qt6::Charts Qt6::Concurrent handeye::localize)
endif()

handeye_add_plugin(localization
  LOGIC ${localization_logic_sources}
  ${localization_widget_args}
  PLUGIN localizationplugin.cpp
  LOGIC_LIBS handeye::project handeye::localize handeye::localize_store handeye::cgp handeye::imaging
             nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)
if(localization_widget_sources)
  target_compile_definitions(localization PRIVATE HANDEYE_LOCALIZATION_HAVE_PAGE=1)
endif()

if(BUILD_TESTING AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()
