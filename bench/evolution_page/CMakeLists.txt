# bench_evolution_page: evaluations per second of one fixed short run headless (RunController on
# the calling thread) and with the Evolution page open and refreshing at 4 Hz (offscreen), and
# their ratio.
if(TARGET handeye_evolution_widget)
  add_executable(bench_evolution_page bench_evolution_page.cpp)
  target_link_libraries(bench_evolution_page PRIVATE handeye::evolution_widget handeye::demo
                        benchmark::benchmark Qt6::Widgets)
  handeye_warnings(bench_evolution_page)
endif()
