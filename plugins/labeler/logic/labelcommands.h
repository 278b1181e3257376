#pragma once
// The labeler's headless commands (group "label"), QtCore only:
//   label import-labelme PROJECT PATH --class NAME
//   label revisions PROJECT IMAGE --class NAME [--json]
//   label restore PROJECT IMAGE --class NAME --revision N
//   label classes PROJECT [--add NAME --color #rrggbb | --rename OLD NEW | --delete NAME] [--json]
//   label set-role PROJECT IMAGE train|validation|unused
// Each prints a one-line error and returns non-zero on failure, changing nothing.

#include <handeye/api/command.h>

#include <QList>

namespace handeye::labeler {

/// Every headless command of the labeler.
QList<api::Command> labelCommands();

}  // namespace handeye::labeler
