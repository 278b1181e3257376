# Evaluator throughput on the demo iCub fingertip task: a replayed short trace, and the real
# workload (v1 = engine version 1's evaluator, kept in v1evaluator.*, against the engine's).
add_executable(bench_cgp bench_cgp.cpp v1evaluator.cpp v1kernels.cpp)
target_link_libraries(bench_cgp PRIVATE handeye::cgp handeye::demo handeye::imaging
                      benchmark::benchmark nlohmann_json::nlohmann_json opencv_core opencv_imgproc Threads::Threads)
handeye_warnings(bench_cgp)

# Demo fingertip scenes at any size and count, for memory.sh (peak memory of a real run).
add_executable(handeye_bench_scenes scenes.cpp)
target_link_libraries(handeye_bench_scenes PRIVATE handeye::demo opencv_core opencv_imgcodecs)
handeye_warnings(handeye_bench_scenes)

# The same island model over Open MPI ranks (issue #12), run by mpi.sh through mpirun.
if(TARGET handeye_cgpmpi)
  add_executable(bench_cgp_mpi bench_cgp_mpi.cpp)
  target_link_libraries(bench_cgp_mpi PRIVATE handeye::cgp handeye::cgpmpi handeye::demo
                        benchmark::benchmark opencv_core Threads::Threads)
  handeye_warnings(bench_cgp_mpi)
endif()

# The real workload's replays check that every evaluator (v1, and v2 with and without screening,
# output comparison or a memory budget, with the gene and the automatic threshold) reaches the
# decisions recorded on the trace: the "same answers" the throughput ratio is measured on. Run as
# a test (the 10 images' rows, from generation 500) so that an evaluator that starts answering
# differently fails; its timings are not checked.
if(BUILD_TESTING)
  add_test(NAME bench_cgp_same_answers
           COMMAND bench_cgp "--benchmark_filter=BM_Real/engine:[1-5]/images:10/")
  set_tests_properties(bench_cgp_same_answers PROPERTIES
                       ENVIRONMENT HANDEYE_BENCH_WARM=500
                       FAIL_REGULAR_EXPRESSION "ERROR OCCURRED"
                       PASS_REGULAR_EXPRESSION "v2 auto threshold, screening \\(the defaults\\)"
                       TIMEOUT 1200)
endif()
