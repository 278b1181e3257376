# The recipe for the embedded demo project (synthetic Nao-like and iCub-like scenes, fixed seed).
file(GLOB demo_sources CONFIGURE_DEPENDS src/*.cpp)
handeye_add_library(demo SOURCES ${demo_sources}
  PUBLIC_LIBS handeye::common handeye::project opencv_core
  PRIVATE_LIBS handeye::imaging handeye::localize_store handeye::mesh handeye::meshrecords opencv_imgproc)

# demo_contact_sheet OUT.png [SEED]: both tasks with their ground truth (docs/demo-tasks.png).
add_executable(demo_contact_sheet tools/contactsheet.cpp)
target_link_libraries(demo_contact_sheet PRIVATE handeye::demo handeye::imaging opencv_imgproc)
handeye_warnings(demo_contact_sheet)
