# Import / export between a project and other tools' files (image folders, mask PNGs, COCO, labelme).
file(GLOB interchange_sources CONFIGURE_DEPENDS src/*.cpp)
handeye_add_library(interchange SOURCES ${interchange_sources}
  PUBLIC_LIBS handeye::common handeye::project handeye::imaging
  PRIVATE_LIBS nlohmann_json::nlohmann_json opencv_core opencv_imgproc
               opencv_imgcodecs)
