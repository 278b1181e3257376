# The mesh plugin: headless logic (recordings, fusion, evaluation, render, export), the page
# (widget/) and the loadable module. VTK comes in through handeye::meshvtk (explicit modules).
file(GLOB mesh_logic_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/logic/*.cpp)
file(GLOB mesh_widget_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/widget/*.cpp)

set(mesh_widget_args)
if(mesh_widget_sources)
  set(mesh_widget_args WIDGET ${mesh_widget_sources})
endif()

handeye_add_plugin(mesh
  LOGIC ${mesh_logic_sources}
  ${mesh_widget_args}
  PLUGIN meshplugin.cpp
  LOGIC_LIBS handeye::project handeye::mesh handeye::meshvtk_headers handeye::meshrecords nlohmann_json::nlohmann_json
             opencv_core opencv_imgproc opencv_imgcodecs)
if(mesh_widget_sources)
  target_compile_definitions(mesh PRIVATE HANDEYE_MESH_HAVE_PAGE=1)
endif()
# VTK is loaded on first use (logic/vtkbackend.cpp); build it with the plugin.
add_dependencies(mesh handeye_meshvtk)

if(BUILD_TESTING AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()
