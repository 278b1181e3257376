# bench_maskfiles: reading a mask file as import-masks does (the label-image check of
# imaging::readMask) against the plain any-non-zero read it replaced, at camera sizes.
add_executable(bench_maskfiles bench_maskfiles.cpp)
target_link_libraries(bench_maskfiles PRIVATE handeye::imaging benchmark::benchmark opencv_core opencv_imgproc
                      opencv_imgcodecs)
handeye_warnings(bench_maskfiles)
