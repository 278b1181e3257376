# `mpirun ... handeye evolve run|resume --mpi` end to end (issue #12): the real binary under Open
# MPI's mpirun on temporary demo projects. Skipped (GTEST_SKIP, with the reason) only when this
# build has no MPI support or no mpirun.
if(TARGET handeye)
  find_package(MPI COMPONENTS C QUIET)
  add_executable(test_evolution_mpi test_evolution_mpi.cpp)
  target_link_libraries(test_evolution_mpi PRIVATE handeye::test_support handeye::project handeye::demo handeye::cgp
    nlohmann_json::nlohmann_json GTest::gtest Qt6::Core)
  set(mpi_built 0)
  if(TARGET handeye_cgpmpi)
    set(mpi_built 1)
  endif()
  if(NOT MPIEXEC_EXECUTABLE)
    set(MPIEXEC_EXECUTABLE "")
  endif()
  target_compile_definitions(test_evolution_mpi PRIVATE
    HANDEYE_BIN="$<TARGET_FILE:handeye>" HANDEYE_TEST_MPI_BUILT=${mpi_built}
    HANDEYE_TEST_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  add_dependencies(test_evolution_mpi handeye evolution)
  handeye_warnings(test_evolution_mpi)
  add_test(NAME test_evolution_mpi COMMAND test_evolution_mpi)
  # Open MPI refuses root unless told; CI and the test machines run as root.
  set_tests_properties(test_evolution_mpi PROPERTIES TIMEOUT 300
    ENVIRONMENT "QT_QPA_PLATFORM=offscreen;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
endif()
