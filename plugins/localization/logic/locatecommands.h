#pragma once
// The headless `handeye locate ...` commands: simulate, import, capture, train, sweep, evaluate,
// export. QtCore only; each answers --help and --json and prints one-line errors with exit
// code 1 (2 for usage errors).

#include <handeye/api/command.h>

#include <QList>

namespace handeye::localization {

/// All commands of the group "locate".
QList<api::Command> locateCommands();

}  // namespace handeye::localization
