#include <handeye/meshvtk/display.h>

#include <X11/Xlib.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>

#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

namespace handeye::meshvtk {

namespace {

// The Xvfb is started by a small watchdog process (a fork of this one): it holds the read end
// of g_life and stops the Xvfb when every write end is closed, that is when this process ends in
// any way (exit, crash, SIGKILL) or stopXvfb() closes it. A direct child would outlive a killed
// process; PR_SET_PDEATHSIG would follow the thread that forked, not the process.
pid_t g_watchdog = -1;
int g_life = -1;
std::mutex g_lock;

bool canOpen(const char* name) {
  // XOpenDisplay prints nothing on failure and returns null; VTK would abort instead.
  Display* d = XOpenDisplay(name);
  if (!d) return false;
  XCloseDisplay(d);
  return true;
}

void stopXvfb() {
  if (g_watchdog > 0) {
    close(g_life);  // the watchdog stops the Xvfb and exits
    g_life = -1;
    int status = 0;
    waitpid(g_watchdog, &status, 0);
    g_watchdog = -1;
  }
}

// Moves `fd` to a number >= 3 (a process started with a standard stream closed gets pipes
// there, which the children's dup2 onto 0-2 would overwrite). -1 when it cannot.
int aboveStandardStreams(int fd) {
  if (fd >= 3) return fd;
  const int moved = fcntl(fd, F_DUPFD, 3);
  close(fd);
  return moved;
}

std::string findInPath(const char* exe) {
  const char* path = std::getenv("PATH");
  std::string p = path ? path : "/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= p.size()) {
    const std::size_t end = p.find(':', start);
    const std::string dir = p.substr(start, end == std::string::npos ? std::string::npos : end - start);
    const std::string full = (dir.empty() ? "." : dir) + "/" + exe;
    if (access(full.c_str(), X_OK) == 0) return full;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return {};
}

}  // namespace

bool startedOwnDisplay() { return g_watchdog > 0; }

Result<std::string> ensureDisplay() {
  std::lock_guard<std::mutex> guard(g_lock);
  const char* current = std::getenv("DISPLAY");
  if (current && *current && canOpen(current)) return std::string(current);
  const std::string why = current && *current ? "display '" + std::string(current) + "' cannot be opened"
                                              : "$DISPLAY is not set";
  const std::string xvfb = findInPath("Xvfb");
  if (xvfb.empty()) return fail("no display: " + why + " and Xvfb is not installed (Debian package xvfb)");

  stopXvfb();  // an Xvfb of ours whose display cannot be opened any more
  int fds[2], life[2];
  if (pipe(fds) != 0) return fail("no display: " + why + " and no pipe to start Xvfb: " + std::strerror(errno));
  if (pipe(life) != 0) {
    const std::string error = std::strerror(errno);
    close(fds[0]), close(fds[1]);
    return fail("no display: " + why + " and no pipe to start Xvfb: " + error);
  }
  for (int* f : {&fds[0], &fds[1], &life[0], &life[1]}) *f = aboveStandardStreams(*f);
  if (fds[0] < 0 || fds[1] < 0 || life[0] < 0 || life[1] < 0) {
    for (int f : {fds[0], fds[1], life[0], life[1]})
      if (f >= 0) close(f);
    return fail("no display: " + why + " and no pipe to start Xvfb: " + std::strerror(errno));
  }
  // Only the watchdog may hold the read end; the write end stays in this process alone.
  fcntl(life[0], F_SETFD, FD_CLOEXEC);
  fcntl(life[1], F_SETFD, FD_CLOEXEC);
  // Everything the children use is prepared here: after fork() in a process with threads only
  // async-signal-safe calls are allowed.
  const std::string fd = std::to_string(fds[1]);
  const pid_t pid = fork();
  if (pid < 0) {
    const std::string error = std::strerror(errno);
    close(fds[0]), close(fds[1]), close(life[0]), close(life[1]);
    return fail("no display: " + why + " and Xvfb cannot be started: " + error);
  }
  if (pid == 0) {  // the watchdog; it and the Xvfb keep no terminal or pipe of ours open
    close(fds[0]);
    close(life[1]);
    const int devnull = open("/dev/null", O_RDWR);
    if (devnull >= 0) dup2(devnull, 0), dup2(devnull, 1), dup2(devnull, 2);
    // Nothing else of this process stays open in the watchdog or the Xvfb (project files,
    // sockets, pipes a caller waits on): only the two pipe ends they use.
    const unsigned lo = unsigned(std::min(life[0], fds[1])), hi = unsigned(std::max(life[0], fds[1]));
    if (lo > 3) close_range(3, lo - 1, 0);
    if (hi > lo + 1) close_range(lo + 1, hi - 1, 0);
    close_range(hi + 1, ~0U, 0);
    const pid_t server = fork();
    if (server == 0) {
      close(life[0]);
      execl(xvfb.c_str(), "Xvfb", "-displayfd", fd.c_str(), "-screen", "0", "1920x1200x24", "-nolisten",
            "tcp", "-noreset", static_cast<char*>(nullptr));
      _exit(127);
    }
    close(fds[1]);
    if (server < 0) _exit(127);
    char c;
    while (read(life[0], &c, 1) < 0 && errno == EINTR) {
    }
    kill(server, SIGTERM);
    waitpid(server, nullptr, 0);
    _exit(0);
  }
  close(fds[1]);
  close(life[0]);
  // Xvfb writes the display number and a newline once it accepts connections.
  std::string number;
  pollfd p{fds[0], POLLIN, 0};
  for (int waited = 0; waited < 100 && number.find('\n') == std::string::npos; ++waited) {
    if (poll(&p, 1, 100) > 0) {
      char buf[32];
      const ssize_t n = read(fds[0], buf, sizeof buf);
      if (n <= 0) break;
      number.append(buf, std::size_t(n));
    }
  }
  close(fds[0]);
  while (!number.empty() && (number.back() == '\n' || number.back() == '\r')) number.pop_back();
  g_watchdog = pid;
  g_life = life[1];
  if (number.empty()) {
    stopXvfb();
    return fail("no display: " + why + " and Xvfb did not start within 10 s");
  }
  static bool registered = false;
  if (!registered) std::atexit(stopXvfb), registered = true;
  const std::string name = ":" + number;
  setenv("DISPLAY", name.c_str(), 1);
  if (!canOpen(name.c_str())) {
    stopXvfb();
    return fail("no display: " + why + " and the Xvfb started on " + name + " cannot be opened");
  }
  return name;
}

}  // namespace handeye::meshvtk
