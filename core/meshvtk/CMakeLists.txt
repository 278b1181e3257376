# core/meshvtk: VTK for the mesh plugin, no Qt: PLY / STL / OBJ through VTK's writers and readers,
# and the offscreen render of a mesh scene (VTK 9.1 on Debian renders only through X: a display is
# found or an Xvfb started, see display.h). Explicit VTK modules only: Debian's VTK Qt modules link
# Qt5 (DESIGN.md pitfalls); VTK's config needs MPI::MPI_C first.
# A shared library: the mesh plugin loads it late (backend.h), tests link it directly.
find_package(MPI REQUIRED COMPONENTS C)
find_package(X11 REQUIRED)
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel CommonColor FiltersCore FiltersSources
  FiltersGeneral IOGeometry IOPLY RenderingCore RenderingOpenGL2 RenderingFreeType RenderingAnnotation
  InteractionStyle)
file(GLOB meshvtk_sources CONFIGURE_DEPENDS src/*.cpp)
add_library(handeye_meshvtk SHARED ${meshvtk_sources})
add_library(handeye::meshvtk ALIAS handeye_meshvtk)
target_include_directories(handeye_meshvtk PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(handeye_meshvtk PUBLIC handeye::mesh opencv_core
  PRIVATE X11::X11 VTK::CommonCore VTK::CommonDataModel VTK::CommonColor VTK::FiltersCore
    VTK::FiltersSources VTK::FiltersGeneral VTK::IOGeometry VTK::IOPLY VTK::RenderingCore
    VTK::RenderingOpenGL2 VTK::RenderingFreeType VTK::RenderingAnnotation VTK::InteractionStyle)
handeye_warnings(handeye_meshvtk)
install(TARGETS handeye_meshvtk LIBRARY DESTINATION lib)
# VTK's object factories (OpenGL2 render window, FreeType text) register through this.
vtk_module_autoinit(TARGETS handeye_meshvtk MODULES VTK::RenderingOpenGL2 VTK::RenderingFreeType
  VTK::InteractionStyle)

# The headers alone (types of backend.h) for the plugin, which loads the library itself.
add_library(handeye_meshvtk_headers INTERFACE)
add_library(handeye::meshvtk_headers ALIAS handeye_meshvtk_headers)
target_include_directories(handeye_meshvtk_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(handeye_meshvtk_headers INTERFACE handeye::mesh opencv_core ${CMAKE_DL_LIBS})
