add_library(handeye_common INTERFACE)
add_library(handeye::common ALIAS handeye_common)
target_include_directories(handeye_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common/include)

add_subdirectory(imaging)
add_subdirectory(project)
add_subdirectory(interchange)
add_subdirectory(cgp)
add_subdirectory(localize)
