# One folder per library / plugin; each adds its own test executables with add_test().
set(HANDEYE_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
file(GLOB children LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(child ${children})
  if(IS_DIRECTORY ${child} AND EXISTS ${child}/CMakeLists.txt)
    add_subdirectory(${child})
  endif()
endforeach()
