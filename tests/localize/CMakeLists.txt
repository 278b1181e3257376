# Tests of core/localize: kinematics, simulator, features, ANN, GP, exports (the exported C++ is
# compiled with the C++ compiler, the ONNX file passes ONNX's own checker and shape inference
# and is loaded by OpenCV's dnn module), capture.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs dnn)
find_package(Protobuf REQUIRED)
find_package(ONNX REQUIRED)
add_executable(test_localize test_localize.cpp)
target_link_libraries(test_localize PRIVATE handeye::localize opencv_core opencv_imgproc
  opencv_imgcodecs opencv_dnn onnx onnx_proto protobuf::libprotobuf GTest::gtest_main)
target_compile_definitions(test_localize PRIVATE HANDEYE_CXX="${CMAKE_CXX_COMPILER}")
handeye_warnings(test_localize)
add_test(NAME localize COMMAND test_localize)
set_tests_properties(localize PROPERTIES TIMEOUT 300)
