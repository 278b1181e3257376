# Evaluator / evolution throughput on the demo iCub fingertip task (replayed real trace).
add_executable(bench_cgp bench_cgp.cpp)
target_link_libraries(bench_cgp PRIVATE handeye::cgp handeye::demo handeye::imaging
                      benchmark::benchmark opencv_core Threads::Threads)
handeye_warnings(bench_cgp)
