# CGP-IP islands over Open MPI (issue #12): the engine's IslandTransport over MPI point-to-point
# messages with deadlines, and the dataset as bytes for the ranks that never open the project.
# No Qt. Built only when find_package(MPI) finds the C bindings; without it handeye still builds
# and `evolve run --mpi` says that MPI support is not built in.
find_package(MPI COMPONENTS C QUIET)
if(NOT MPI_C_FOUND)
  message(STATUS "handeye: MPI (C bindings) not found; evolve run --mpi is not built in")
  return()
endif()
handeye_add_library(cgpmpi SOURCES src/transport.cpp src/datasetbytes.cpp
  PUBLIC_LIBS handeye::cgp handeye::common opencv_core
  PRIVATE_LIBS MPI::MPI_C)
target_compile_definitions(handeye_cgpmpi INTERFACE HANDEYE_HAVE_MPI=1
  # The C API only: mpi.h would otherwise pull in the deprecated C++ bindings (libmpi_cxx).
  PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
