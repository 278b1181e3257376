# bench_mesh: fusion of a 5-view approach (Table I), the fusion curve up to 10,000 points, the
# per-view step and e_mean.
add_executable(bench_mesh bench_mesh.cpp)
target_link_libraries(bench_mesh PRIVATE handeye::mesh benchmark::benchmark opencv_core)
handeye_warnings(bench_mesh)
