# Evaluator throughput on the demo iCub fingertip task: a replayed short trace, and the real
# workload (v1 = engine version 1's evaluator, kept in v1evaluator.*, against the engine's).
add_executable(bench_cgp bench_cgp.cpp v1evaluator.cpp)
target_link_libraries(bench_cgp PRIVATE handeye::cgp handeye::demo handeye::imaging
                      benchmark::benchmark nlohmann_json::nlohmann_json opencv_core Threads::Threads)
handeye_warnings(bench_cgp)
