file(GLOB project_sources CONFIGURE_DEPENDS src/*.cpp)
handeye_add_library(project SOURCES ${project_sources}
  PUBLIC_LIBS handeye::common opencv_core
  PRIVATE_LIBS SQLite::SQLite3 opencv_imgcodecs opencv_imgproc)
