#include <handeye/api/invocation.h>

#include <nlohmann/json.hpp>

#include <QRegularExpression>

#include <utility>

namespace handeye::api {

Invocation::Invocation(CommandIO& io_, QString usage_, const QString& description, int usageErrorCode)
    : io(io_), usage(std::move(usage_)), m_usageErrorCode(usageErrorCode) {
  parser.setApplicationDescription(description);
  parser.setSingleDashWordOptionMode(QCommandLineParser::ParseAsLongOptions);
  parser.addOption({{"h", "help"}, "Show this help."});
  parser.addOption({"json", "Print one JSON object at the end."});
}

void Invocation::positional(const QString& name, const QString& help, const QString& syntax) {
  parser.addPositionalArgument(name, help, syntax);
  m_positionalSyntax += (m_positionalSyntax.isEmpty() ? "" : " ") + syntax;
}

std::optional<int> Invocation::parse(const QStringList& args, int minPositional, int maxPositional) {
  QStringList full = args;
  full.prepend(usage);
  const bool ok = parser.parse(full);
  io.json = io.json || parser.isSet("json");
  if (ok && parser.isSet("help")) {
    QString text = parser.helpText();
    text.replace(QRegularExpression("^Usage: \\S+"), "Usage: " + usage);
    io.out << text;
    io.out.flush();
    return 0;
  }
  if (!ok) return usageError(parser.errorText().toLower());
  const int n = int(parser.positionalArguments().size());
  if (n < minPositional) return usageError("missing arguments; usage: " + usage + " " + m_positionalSyntax);
  if (maxPositional >= 0 && n > maxPositional)
    return usageError("unexpected argument '" + parser.positionalArguments().at(maxPositional) +
                      "'; usage: " + usage + " " + m_positionalSyntax);
  return std::nullopt;
}

int Invocation::error(const QString& message, int code) {
  const QString line = message.simplified();
  io.err << "error: " << line << '\n';
  io.err.flush();
  if (io.json) {
    const nlohmann::json j{{"ok", false}, {"error", line.toStdString()}};
    io.out << QString::fromStdString(j.dump()) << '\n';
    io.out.flush();
  }
  return code;
}

void Invocation::warn(const QString& message) {
  io.err << "warning: " << message << '\n';
  io.err.flush();
}

}  // namespace handeye::api
