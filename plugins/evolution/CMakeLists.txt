# The evolution plugin: headless logic (runs, commands), the page (widget/, by the page engineer)
# and the loadable module.
file(GLOB evolution_logic_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/logic/*.cpp)
file(GLOB evolution_widget_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/widget/*.cpp)

set(evolution_widget_args)
if(evolution_widget_sources)
  set(evolution_widget_args WIDGET ${evolution_widget_sources}
      WIDGET_LIBS Qt6::Charts Qt6::Svg Qt6::SvgWidgets Qt6::Concurrent handeye::imaging handeye::cgp)
endif()

handeye_add_plugin(evolution
  LOGIC ${evolution_logic_sources}
  ${evolution_widget_args}
  PLUGIN evolutionplugin.cpp
  LOGIC_LIBS handeye::project handeye::cgp handeye::imaging nlohmann_json::nlohmann_json
             opencv_core opencv_imgproc)
# evolve run --mpi (issue #12) when core/cgpmpi was built (MPI found); logic/mpirun.cpp says
# otherwise that MPI support is not built in.
if(TARGET handeye_cgpmpi)
  target_link_libraries(handeye_evolution_logic PUBLIC handeye::cgpmpi)
endif()
target_link_libraries(handeye_evolution_logic PUBLIC ${CMAKE_DL_LIBS})
if(evolution_widget_sources)
  target_compile_definitions(evolution PRIVATE HANDEYE_EVOLUTION_HAVE_PAGE=1)
endif()

if(BUILD_TESTING AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()
