# The plugin API libraries (shared, so Job / JobRunner / HostContext metaobjects exist once across
# the host and every plugin), the host's own logic (static, testable) and the `handeye` executable.

# ---- plugin API: QtCore part -----------------------------------------------------------------
add_library(handeye_api_core SHARED
  api/include/handeye/api/command.h
  api/include/handeye/api/hostcontext.h
  api/include/handeye/api/invocation.h
  api/src/invocation.cpp
  api/src/job.cpp
  api/src/progressprinter.cpp)
add_library(handeye::api_core ALIAS handeye_api_core)
target_include_directories(handeye_api_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/api/include)
target_link_libraries(handeye_api_core PUBLIC Qt6::Core PRIVATE nlohmann_json::nlohmann_json)
set_target_properties(handeye_api_core PROPERTIES AUTOMOC ON VERSION ${PROJECT_VERSION} SOVERSION 1
  INSTALL_RPATH "$ORIGIN")
handeye_warnings(handeye_api_core)

# ---- plugin API: adds the IPlugin interface and QtWidgets --------------------------------------
add_library(handeye_api SHARED
  api/include/handeye/api/plugin.h
  api/src/plugin.cpp)
add_library(handeye::api ALIAS handeye_api)
target_link_libraries(handeye_api PUBLIC handeye::api_core Qt6::Widgets)
set_target_properties(handeye_api PROPERTIES AUTOMOC ON VERSION ${PROJECT_VERSION} SOVERSION 1
  INSTALL_RPATH "$ORIGIN")
handeye_warnings(handeye_api)

# ---- the host's logic (plugin loading, CLI, main window), linked by the exe and its tests ------
file(GLOB app_sources CONFIGURE_DEPENDS src/*.cpp src/*.h)
list(FILTER app_sources EXCLUDE REGEX "/main\\.cpp$")
add_library(handeye_app STATIC ${app_sources})
add_library(handeye::app ALIAS handeye_app)
target_include_directories(handeye_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(handeye_app PUBLIC handeye::api handeye::project handeye::imaging
  handeye::demo Qt6::Core Qt6::Gui Qt6::Widgets)
if(TARGET handeye::interchange)
  target_link_libraries(handeye_app PUBLIC handeye::interchange)
  target_compile_definitions(handeye_app PUBLIC HANDEYE_HAVE_INTERCHANGE=1)
endif()
target_compile_definitions(handeye_app PRIVATE HANDEYE_VERSION="${PROJECT_VERSION}")
set_target_properties(handeye_app PROPERTIES AUTOMOC ON)
handeye_warnings(handeye_app)

add_executable(handeye src/main.cpp)
target_link_libraries(handeye PRIVATE handeye::app)
set_target_properties(handeye PROPERTIES INSTALL_RPATH "$ORIGIN/../lib")
handeye_warnings(handeye)

install(TARGETS handeye RUNTIME DESTINATION bin)
install(TARGETS handeye_api_core handeye_api LIBRARY DESTINATION lib)
