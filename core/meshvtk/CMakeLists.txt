# core/meshvtk: VTK for the mesh plugin, no Qt: PLY / STL / OBJ through VTK's writers and readers,
# and the offscreen render of a mesh scene (VTK 9.1 on Debian renders only through X: a display is
# found or an Xvfb started, see display.h). Explicit VTK modules only: Debian's VTK Qt modules link
# Qt5 (DESIGN.md pitfalls); VTK's config needs MPI::MPI_C first.
find_package(MPI REQUIRED COMPONENTS C)
find_package(X11 REQUIRED)
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel CommonColor FiltersCore FiltersSources
  FiltersGeneral IOGeometry IOPLY RenderingCore RenderingOpenGL2 RenderingFreeType RenderingAnnotation
  InteractionStyle)
file(GLOB meshvtk_sources CONFIGURE_DEPENDS src/*.cpp)
handeye_add_library(meshvtk SOURCES ${meshvtk_sources}
  PUBLIC_LIBS handeye::mesh opencv_core
  PRIVATE_LIBS X11::X11 VTK::CommonCore VTK::CommonDataModel VTK::CommonColor VTK::FiltersCore
    VTK::FiltersSources VTK::FiltersGeneral VTK::IOGeometry VTK::IOPLY VTK::RenderingCore
    VTK::RenderingOpenGL2 VTK::RenderingFreeType VTK::RenderingAnnotation VTK::InteractionStyle)
# VTK's object factories (OpenGL2 render window, FreeType text) register through this.
vtk_module_autoinit(TARGETS handeye_meshvtk MODULES VTK::RenderingOpenGL2 VTK::RenderingFreeType
  VTK::InteractionStyle)
