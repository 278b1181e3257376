# core/mesh: in-hand views -> 3D points -> convex mesh, diameters, e_mean, grasp aperture, the
# six-object simulator and the recording folder layout. No Qt, no VTK (VTK lives in core/meshvtk).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Qhull REQUIRED)
file(GLOB mesh_sources CONFIGURE_DEPENDS src/*.cpp)
handeye_add_library(mesh SOURCES ${mesh_sources}
  PUBLIC_LIBS handeye::common opencv_core Eigen3::Eigen
  PRIVATE_LIBS Qhull::qhull_r opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
