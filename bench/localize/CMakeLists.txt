# bench_localize: training the paper's network (13-10-1, ~1800 epochs, ~800 rows) and predicting
# 10,000 rows with it (the issue's "< 1 us per row on one core"), plus the exported ONNX in cv::dnn.
find_package(OpenCV 4 REQUIRED COMPONENTS core dnn)
add_executable(bench_localize bench_localize.cpp)
target_link_libraries(bench_localize PRIVATE handeye::localize benchmark::benchmark opencv_core opencv_dnn)
handeye_warnings(bench_localize)
