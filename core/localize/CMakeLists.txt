# core/localize: feature vectors (Table 1), the robot-head simulator, the paper's ANN, symbolic
# regression, stereo triangulation and the Table 2 / Table 3 figures. No Qt.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(ONNX REQUIRED)
file(GLOB localize_sources CONFIGURE_DEPENDS src/*.cpp)
handeye_add_library(localize SOURCES ${localize_sources}
  PUBLIC_LIBS handeye::common opencv_core Eigen3::Eigen
  PRIVATE_LIBS opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json onnx_proto
               protobuf::libprotobuf)
add_subdirectory(store)
