# Shared build helpers for handeye.

# Warnings for our own targets (never for third-party code).
function(handeye_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
endfunction()

# handeye_add_library(NAME [STATIC] SOURCES ... [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
# Creates handeye_<NAME> with alias handeye::<NAME> and include/ as its public include dir.
function(handeye_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  add_library(handeye_${name} STATIC ${ARG_SOURCES})
  add_library(handeye::${name} ALIAS handeye_${name})
  target_include_directories(handeye_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                              PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(handeye_${name} PUBLIC ${ARG_PUBLIC_LIBS} PRIVATE ${ARG_PRIVATE_LIBS})
  handeye_warnings(handeye_${name})
endfunction()

# handeye_add_plugin(NAME LOGIC <sources> WIDGET <sources> PLUGIN <sources>
#                    [LOGIC_LIBS ...] [WIDGET_LIBS ...])
# Builds handeye_<NAME>_logic (static, QtCore only, no widgets), handeye_<NAME>_widget (static,
# QtWidgets) and the loadable module <NAME> in the plugin directory. The plugin's JSON metadata
# <NAME>.json must sit beside the CMakeLists.txt; a missing file stops the configure step.
function(handeye_add_plugin name)
  cmake_parse_arguments(ARG "" "" "LOGIC;WIDGET;PLUGIN;LOGIC_LIBS;WIDGET_LIBS" ${ARGN})
  set(meta ${CMAKE_CURRENT_SOURCE_DIR}/${name}.json)
  if(NOT EXISTS ${meta})
    message(FATAL_ERROR "handeye_add_plugin(${name}): metadata file ${meta} is missing")
  endif()
  file(READ ${meta} meta_text)
  string(JSON meta_id ERROR_VARIABLE meta_err GET "${meta_text}" id)
  if(meta_err)
    message(FATAL_ERROR "handeye_add_plugin(${name}): ${meta} has no \"id\": ${meta_err}")
  endif()
  if(ARG_LOGIC)
    add_library(handeye_${name}_logic STATIC ${ARG_LOGIC})
    add_library(handeye::${name}_logic ALIAS handeye_${name}_logic)
    target_include_directories(handeye_${name}_logic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/logic)
    target_link_libraries(handeye_${name}_logic PUBLIC Qt6::Core handeye::api_core ${ARG_LOGIC_LIBS})
    set_target_properties(handeye_${name}_logic PROPERTIES AUTOMOC ON)
    handeye_warnings(handeye_${name}_logic)
  endif()
  if(ARG_WIDGET)
    add_library(handeye_${name}_widget STATIC ${ARG_WIDGET})
    add_library(handeye::${name}_widget ALIAS handeye_${name}_widget)
    target_include_directories(handeye_${name}_widget PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/widget)
    target_link_libraries(handeye_${name}_widget PUBLIC Qt6::Widgets handeye::api ${ARG_WIDGET_LIBS})
    if(ARG_LOGIC)
      target_link_libraries(handeye_${name}_widget PUBLIC handeye_${name}_logic)
    endif()
    set_target_properties(handeye_${name}_widget PROPERTIES AUTOMOC ON)
    handeye_warnings(handeye_${name}_widget)
  endif()
  add_library(${name} MODULE ${ARG_PLUGIN} ${meta})
  # Installed plugins live in lib/handeye/plugins and find handeye_api in lib/ ($ORIGIN/../..);
  # build-tree plugins use CMake's absolute build RPATH.
  set_target_properties(${name} PROPERTIES AUTOMOC ON PREFIX "lib"
                        LIBRARY_OUTPUT_DIRECTORY ${HANDEYE_PLUGIN_OUTPUT_DIR}
                        INSTALL_RPATH "$ORIGIN/../..")
  target_link_libraries(${name} PRIVATE handeye::api)
  if(ARG_LOGIC)
    target_link_libraries(${name} PRIVATE handeye_${name}_logic)
  endif()
  if(ARG_WIDGET)
    target_link_libraries(${name} PRIVATE handeye_${name}_widget)
  endif()
  handeye_warnings(${name})
  install(TARGETS ${name} LIBRARY DESTINATION lib/handeye/plugins)
endfunction()
