# The labeler plugin: logic (QtCore + OpenCV, no widgets), widget (the page), plugin, tests.
set(labeler_logic
  logic/maskedit.h logic/maskedit.cpp
  logic/labelsession.h logic/labelsession.cpp
  logic/labelio.h logic/labelio.cpp
  logic/labelcommands.h logic/labelcommands.cpp
  logic/shortcuts.h)
set(labeler_logic_libs handeye::project handeye::imaging handeye::cgp opencv_core opencv_imgproc)
if(TARGET handeye::interchange)
  list(APPEND labeler_logic_libs handeye::interchange)
endif()

handeye_add_plugin(labeler
  LOGIC ${labeler_logic}
  WIDGET widget/labelcanvas.h widget/labelcanvas.cpp
         widget/maskcommand.h widget/maskcommand.cpp
         widget/labelerpage.h widget/labelerpage.cpp
  PLUGIN labelerplugin.cpp
  LOGIC_LIBS ${labeler_logic_libs})
if(TARGET handeye::interchange)
  target_compile_definitions(handeye_labeler_logic PRIVATE HANDEYE_HAVE_INTERCHANGE=1)
endif()

if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
