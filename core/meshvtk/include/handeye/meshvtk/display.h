#pragma once
// An X display for VTK 9.1 from Debian, which renders only through X (vtkXOpenGLRenderWindow)
// and aborts without one. ensureDisplay() checks $DISPLAY with XOpenDisplay and, when it is not
// set or cannot be opened, starts a private Xvfb (`Xvfb -displayfd`), points $DISPLAY at it for
// this process and stops it when the process ends, however it ends (a watchdog process stops the
// Xvfb once this process is gone, even after SIGKILL). It never aborts: failure is one line.

#include <handeye/common/result.h>

#include <string>

namespace handeye::meshvtk {

/// The display in use (":0", ":57" ...) or an error such as "no display: $DISPLAY is not set and
/// Xvfb is not installed (Debian package xvfb)".
Result<std::string> ensureDisplay();

/// True when this process started its own Xvfb.
bool startedOwnDisplay();

}  // namespace handeye::meshvtk
