# handeye::localize_store: core/localize datasets in a project's LocalizationStore (shared by the
# localization plugin and the demo recipe). No Qt.
handeye_add_library(localize_store SOURCES src/datasetstore.cpp
  PUBLIC_LIBS handeye::localize handeye::project nlohmann_json::nlohmann_json)
