# The recipe for the embedded demo project (synthetic Nao-like and iCub-like scenes, fixed seed).
file(GLOB demo_sources CONFIGURE_DEPENDS src/*.cpp)
handeye_add_library(demo SOURCES ${demo_sources}
  PUBLIC_LIBS handeye::common handeye::project opencv_core
  PRIVATE_LIBS handeye::imaging opencv_imgproc)
