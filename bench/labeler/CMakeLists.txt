# bench_labeler: brush segment event-to-painted time on the real page (offscreen) and the time
# to save a 1280x960 mask revision.
if(TARGET handeye_labeler_widget)
  add_executable(bench_labeler bench_labeler.cpp)
  target_link_libraries(bench_labeler PRIVATE handeye::labeler_widget benchmark::benchmark
                        Qt6::Widgets opencv_core opencv_imgproc)
  handeye_warnings(bench_labeler)
endif()
