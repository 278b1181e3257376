# Deliberately broken plugins (and one good one with a page) for the host's plugin tests. All go to
# lib/handeye/test-plugins (not installed, never loaded unless a test passes --plugin-dir), so the
# folder users load from holds only real plugins and a new user's welcome page shows no refusals.
set(HANDEYE_TEST_PLUGIN_DIR ${CMAKE_BINARY_DIR}/lib/handeye/test-plugins)
# Build trees from before the move still hold the wrong-API plugin in the user plugin folder.
file(REMOVE ${HANDEYE_PLUGIN_OUTPUT_DIR}/libhandeye_test_wrongapi.so)

function(handeye_test_plugin name)
  cmake_parse_arguments(ARG "" "OUTPUT" "SOURCES;LIBS;DEFINES" ${ARGN})
  add_library(${name} MODULE ${ARG_SOURCES})
  set_target_properties(${name} PROPERTIES AUTOMOC ON PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${ARG_OUTPUT})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE ${ARG_DEFINES})
  handeye_warnings(${name})
endfunction()

handeye_test_plugin(handeye_test_wrongapi OUTPUT ${HANDEYE_TEST_PLUGIN_DIR}
  SOURCES wrongapi.cpp wrongapi.json LIBS Qt6::Core)
handeye_test_plugin(handeye_test_missingsymbol OUTPUT ${HANDEYE_TEST_PLUGIN_DIR}
  SOURCES missingsymbol.cpp missingsymbol.json LIBS handeye::api)
handeye_test_plugin(handeye_test_throws OUTPUT ${HANDEYE_TEST_PLUGIN_DIR}
  SOURCES throws.cpp throws.json LIBS handeye::api)
handeye_test_plugin(handeye_test_badmeta OUTPUT ${HANDEYE_TEST_PLUGIN_DIR}
  SOURCES badmeta.cpp badmeta.json LIBS handeye::api)
handeye_test_plugin(handeye_test_refuses OUTPUT ${HANDEYE_TEST_PLUGIN_DIR}
  SOURCES refuses.cpp refuses.json LIBS handeye::api)
# The good plugin (a page and two commands), and the same plugin again under another file name:
# the second copy must be refused as a duplicate id.
handeye_test_plugin(handeye_test_page OUTPUT ${HANDEYE_TEST_PLUGIN_DIR}
  SOURCES testpage.cpp testpage.json LIBS handeye::api)
handeye_test_plugin(handeye_test_page_duplicate OUTPUT ${HANDEYE_TEST_PLUGIN_DIR}
  SOURCES testpage.cpp testpage.json LIBS handeye::api)

add_custom_target(handeye_test_plugins DEPENDS handeye_test_wrongapi handeye_test_missingsymbol
  handeye_test_throws handeye_test_badmeta handeye_test_refuses handeye_test_page
  handeye_test_page_duplicate)
