#pragma once
// The headless `handeye evolve ...` commands: run, status, resume, export, graph, apply.
// QtCore only; each answers --help and --json and prints one-line errors with exit code 1.

#include <handeye/api/command.h>

#include <QList>

namespace handeye::evolution {

/// All commands of the group "evolve".
QList<api::Command> evolveCommands();

}  // namespace handeye::evolution
