# Every subfolder with a CMakeLists.txt: logic/ and cli/ (evolve engineer), page/ (page engineer).
file(GLOB evolution_test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${evolution_test_dirs})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
