# One folder per library / plugin; each adds its own test executables with add_test().
set(HANDEYE_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
file(GLOB children LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(child ${children})
  # support/ is added by the top level, before the plugins whose tests use it.
  if(IS_DIRECTORY ${child} AND EXISTS ${child}/CMakeLists.txt AND NOT child MATCHES "/support$")
    add_subdirectory(${child})
  endif()
endforeach()
