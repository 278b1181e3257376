# core/meshrecords: core/mesh recordings in and out of a project's MeshStore (PNG-encoded views).
# The glue between handeye::mesh and handeye::project, used by the mesh plugin and the demo recipe.
file(GLOB meshrecords_sources CONFIGURE_DEPENDS src/*.cpp)
handeye_add_library(meshrecords SOURCES ${meshrecords_sources}
  PUBLIC_LIBS handeye::mesh handeye::project
  PRIVATE_LIBS nlohmann_json::nlohmann_json opencv_imgcodecs)
