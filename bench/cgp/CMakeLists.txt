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
