file(GLOB imaging_sources CONFIGURE_DEPENDS src/*.cpp)
handeye_add_library(imaging SOURCES ${imaging_sources}
  PUBLIC_LIBS handeye::common opencv_core
  PRIVATE_LIBS handeye::cgp_runtime opencv_imgproc opencv_imgcodecs)
