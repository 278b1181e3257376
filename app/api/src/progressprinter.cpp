// ProgressPrinter: a redrawn bar on a terminal, rate-limited plain lines otherwise.
#include <handeye/api/command.h>

#include <QElapsedTimer>

namespace handeye::api {

namespace {
constexpr qint64 kBarIntervalMs = 50;  // redraw at most 20 times a second
constexpr int kBarWidth = 30;

qint64 monotonicMs() {
  static QElapsedTimer timer = [] {
    QElapsedTimer t;
    t.start();
    return t;
  }();
  return timer.elapsed();
}
}  // namespace

ProgressPrinter::ProgressPrinter(CommandIO& io, QString label, Clock clock)
    : m_io(io), m_label(std::move(label)), m_clock(clock ? std::move(clock) : Clock(monotonicMs)) {}

ProgressPrinter::~ProgressPrinter() { finish(); }

void ProgressPrinter::printPlain(qint64 done, qint64 total) {
  m_io.err << m_label << ": " << done << '/' << total << '\n';
  m_io.err.flush();
}

void ProgressPrinter::update(qint64 done, qint64 total) {
  if (m_finished) return;
  const qint64 now = m_clock();
  const bool last = total > 0 && done >= total;
  m_done = done;
  m_total = total;
  if (m_io.errIsTerminal) {
    if (!last && m_lastMs >= 0 && now - m_lastMs < kBarIntervalMs) return;
    const double frac = total > 0 ? double(done) / double(total) : 0.0;
    const int filled = int(frac * kBarWidth + 0.5);
    m_io.err << '\r' << m_label << " [" << QString(filled, QChar('#'))
             << QString(kBarWidth - filled, QChar(' ')) << "] " << done << '/' << total;
    m_io.err.flush();
  } else {
    // A log (CI, a pipe) gets the first state, then one line per interval, then the end.
    if (!last && m_lastMs >= 0 && now - m_lastMs < kPlainIntervalMs) {
      m_lastPrinted = false;
      return;
    }
    printPlain(done, total);
    if (last) m_finished = true;  // the final line is out; later updates would repeat it
  }
  m_lastPrinted = true;
  m_lastMs = now;
}

void ProgressPrinter::finish() {
  if (m_finished) return;
  m_finished = true;
  if (m_io.errIsTerminal) {
    if (m_lastMs >= 0) {
      m_io.err << '\n';
      m_io.err.flush();
    }
  } else if (!m_lastPrinted && m_done >= 0) {
    printPlain(m_done, m_total);  // a run that stopped early still ends with its last state
  }
}

}  // namespace handeye::api
