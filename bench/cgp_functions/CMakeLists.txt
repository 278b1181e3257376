# Per-function timing of the CGP-IP function set on 320x240 CV_32F (finds the slow ones).
add_executable(bench_cgp_functions bench_cgp_functions.cpp)
target_link_libraries(bench_cgp_functions PRIVATE handeye::cgp_runtime benchmark::benchmark
                      opencv_core opencv_imgproc)
handeye_warnings(bench_cgp_functions)
