# The host's tests: CLI end-to-end (the real binary through QProcess), plugin loading with the
# deliberately broken plugins, the job runner, and the main window offscreen.
# handeye_app_test(NAME SOURCES ... LIBS ... [CASES fn ...]): with CASES, each QtTest function
# is its own ctest entry (they start several processes each) so that ctest -j spreads them.
function(handeye_app_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;CASES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE Qt6::Test ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE
    HANDEYE_BIN="$<TARGET_FILE:handeye>"
    HANDEYE_TEST_PLUGIN_DIR="${CMAKE_BINARY_DIR}/lib/handeye/test-plugins"
    HANDEYE_PLUGIN_OUTPUT_DIR="${HANDEYE_PLUGIN_OUTPUT_DIR}")
  set_target_properties(${name} PROPERTIES AUTOMOC ON)
  add_dependencies(${name} handeye handeye_test_plugins)
  if(TARGET labeler AND TARGET evolution)
    add_dependencies(${name} labeler evolution)  # test_cli's --help loop runs every plugin command
  endif()
  handeye_warnings(${name})
  if(NOT ARG_CASES)
    add_test(NAME ${name} COMMAND ${name})
    set(tests ${name})
  else()
    set(tests "")
    foreach(fn ${ARG_CASES})
      add_test(NAME ${name}.${fn} COMMAND ${name} ${fn})
      list(APPEND tests ${name}.${fn})
    endforeach()
  endif()
  set_tests_properties(${tests} PROPERTIES TIMEOUT 120
    ENVIRONMENT "QT_QPA_PLATFORM=offscreen;HANDEYE_PLUGIN_PATH=")
endfunction()

handeye_app_test(test_app_cli SOURCES test_cli.cpp testutil.h
  LIBS Qt6::Core handeye::project opencv_core opencv_imgcodecs SQLite::SQLite3
  CASES versionAndHelp everyCommandAndGroupAnswersHelp everyCommandErrorStartsWithError
        unknownCommandAndUsage createInfoImportExportRoundTrip demoCreate
        missingProjectFile fileThatIsNotSqlite truncatedProject corruptProject
        projectFromNewerSchema readOnlyLocation createRefusesExistingFile imageThatDoesNotDecode
        maskOfDifferentSize labelImageMasks emptyFolder badRole labelmeHugeWidthAndEmptyLabel
        exportMasksFailureLeavesNothing imageWithSamePixelsIsReportedApart guiWithoutDisplay pluginDirectoryThatDoesNotExist)
# The two loops over every command start about 50 processes each.
set_tests_properties(test_app_cli.everyCommandAndGroupAnswersHelp test_app_cli.everyCommandErrorStartsWithError
  PROPERTIES TIMEOUT 400)
handeye_app_test(test_app_kill SOURCES test_kill.cpp testutil.h
  LIBS Qt6::Core handeye::project opencv_core opencv_imgcodecs)
handeye_app_test(test_app_plugins SOURCES test_plugins.cpp testutil.h LIBS handeye::app
  CASES brokenPluginsAreListedWithReasons userPluginFolderHoldsNoTestPlugin
        goodPluginLoadsWithCommandsAndPage pluginCommandsRun pluginPathEnvironment metaDataChecks
        inProcessLoading)
handeye_app_test(test_app_jobs SOURCES test_jobs.cpp LIBS handeye::api_core)
handeye_app_test(test_app_gui SOURCES test_gui.cpp testutil.h LIBS handeye::app Qt6::Widgets handeye::test_support)
handeye_app_test(test_app_backup SOURCES test_backup.cpp testutil.h
  LIBS Qt6::Core handeye::project opencv_core opencv_imgcodecs
  CASES backupWhileAnotherWriterCommits refusesExistingOutputUnlessForced badOutputLeavesNothing
        commandCheckpointsTheWalWhenItCloses helpNamesTheCommand)
