// ProgressPrinter: a redrawn bar on a terminal, rate-limited plain lines otherwise.
#include <handeye/api/command.h>

#include <QDateTime>

namespace handeye::api {

namespace {
constexpr qint64 kPlainIntervalMs = 500;  // at most two plain lines a second
constexpr int kBarWidth = 30;
}  // namespace

ProgressPrinter::ProgressPrinter(CommandIO& io, QString label) : m_io(io), m_label(std::move(label)) {}

ProgressPrinter::~ProgressPrinter() { finish(); }

void ProgressPrinter::update(qint64 done, qint64 total) {
  if (m_finished) return;
  const qint64 now = QDateTime::currentMSecsSinceEpoch();
  const bool last = total > 0 && done >= total;
  if (m_io.errIsTerminal) {
    if (!last && m_lastMs >= 0 && now - m_lastMs < 50) return;  // redraw at most 20 times a second
    const double frac = total > 0 ? double(done) / double(total) : 0.0;
    const int filled = int(frac * kBarWidth + 0.5);
    m_io.err << '\r' << m_label << " [" << QString(filled, QChar('#'))
             << QString(kBarWidth - filled, QChar(' ')) << "] " << done << '/' << total;
    m_io.err.flush();
  } else {
    if (!last && m_lastMs >= 0 && now - m_lastMs < kPlainIntervalMs) return;
    m_io.err << m_label << ": " << done << '/' << total << '\n';
    m_io.err.flush();
  }
  m_lastMs = now;
}

void ProgressPrinter::finish() {
  if (m_finished) return;
  m_finished = true;
  if (m_io.errIsTerminal && m_lastMs >= 0) {
    m_io.err << '\n';
    m_io.err.flush();
  }
}

}  // namespace handeye::api
