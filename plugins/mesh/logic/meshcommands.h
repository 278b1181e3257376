#pragma once
// The `mesh` commands: simulate, import, list, fuse, evaluate, render, export, grasp.

#include <handeye/api/command.h>

#include <QList>

namespace handeye::meshplugin {

/// The headless commands of group "mesh".
QList<api::Command> meshCommands();

}  // namespace handeye::meshplugin
