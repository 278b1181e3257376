#include <handeye/cgp/graph.h>
#include <handeye/cgp/objects.h>
#include <handeye/common/numbers.h>

#include <cgpruntime.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <vector>

extern char** environ;

namespace handeye::cgp {
namespace {

namespace fs = std::filesystem;

constexpr std::array<const char*, kInputCount> kChannelNames{"grey", "red",        "green", "blue",
                                                             "hue",  "saturation", "value"};

std::string escapeHtml(const std::string& s) {
  std::string r;
  for (char c : s) {
    switch (c) {
      case '&': r += "&amp;"; break;
      case '<': r += "&lt;"; break;
      case '>': r += "&gt;"; break;
      case '"': r += "&quot;"; break;
      default: r += c;
    }
  }
  return r;
}

std::string shortNumber(double v) { return numbers::general(v, 4); }

// The genes a function reads, as shown in its box ("p1=7 p2=-7").
std::string paramLine(const Node& n, unsigned uses) {
  std::string s;
  auto add = [&](const std::string& part) { s += (s.empty() ? "" : " ") + part; };
  if (uses & cgprt::kUsesP0) add("p0=" + shortNumber(n.p0));
  if (uses & cgprt::kUsesP1) add("p1=" + std::to_string(n.p1));
  if (uses & cgprt::kUsesP2) add("p2=" + std::to_string(n.p2));
  if (uses & cgprt::kUsesGaborFreq) add("gf=" + std::to_string(n.gaborFreq));
  if (uses & cgprt::kUsesGaborOrient) add("go=" + std::to_string(n.gaborOrient));
  return s;
}

std::string box(const std::string& title, const std::string& detail, const std::string& image,
                const char* color) {
  std::string s = "<<TABLE BORDER=\"1\" CELLBORDER=\"0\" CELLSPACING=\"2\" BGCOLOR=\"";
  s += color;
  s += "\"><TR><TD><B>" + escapeHtml(title) + "</B></TD></TR>";
  if (!detail.empty()) s += "<TR><TD>" + escapeHtml(detail) + "</TD></TR>";
  if (!image.empty()) s += "<TR><TD><IMG SRC=\"" + escapeHtml(image) + "\"/></TD></TR>";
  return s + "</TABLE>>";
}

Result<void> checkInputs(const std::array<cv::Mat, kInputCount>& inputs) {
  for (int k = 0; k < kInputCount; ++k) {
    const cv::Mat& m = inputs[static_cast<std::size_t>(k)];
    if (m.empty()) return fail("input " + std::to_string(k) + " (" + kChannelNames[static_cast<std::size_t>(k)] + ") is empty");
    if (m.type() != CV_32FC1 && m.type() != CV_8UC1)
      return fail("input " + std::to_string(k) + " (" + kChannelNames[static_cast<std::size_t>(k)] + ") is neither CV_32FC1 nor CV_8UC1");
    if (m.size() != inputs[0].size())
      return fail("input " + std::to_string(k) + " is " + std::to_string(m.cols) + "x" +
                  std::to_string(m.rows) + " but input 0 is " + std::to_string(inputs[0].cols) + "x" +
                  std::to_string(inputs[0].rows));
  }
  return success();
}

cv::Mat thumbnail(const cv::Mat& image, int width) {
  cv::Mat f;
  image.convertTo(f, CV_32F);
  double lo = 0, hi = 0;
  cv::minMaxLoc(f, &lo, &hi);
  cv::Mat u8;
  if (hi > lo)
    f.convertTo(u8, CV_8U, 255.0 / (hi - lo), -lo * 255.0 / (hi - lo));
  else
    f.convertTo(u8, CV_8U);  // constant image: its own value, saturated to [0, 255]
  const int height = std::max(1, static_cast<int>(std::lround(width * double(image.rows) / image.cols)));
  cv::Mat small;
  cv::resize(u8, small, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  return small;
}

Result<void> writePngFile(const fs::path& path, const cv::Mat& image) {
  try {
    if (!cv::imwrite(path.string(), image)) return fail("cannot write '" + path.string() + "'");
  } catch (const cv::Exception& e) {
    return fail("cannot write '" + path.string() + "': " + e.what());
  }
  return success();
}

Result<void> writeText(const fs::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(text.data(), static_cast<std::streamsize>(text.size()));
  f.close();
  if (!f) return fail("cannot write '" + path.string() + "'");
  return success();
}

std::string readFile(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

std::string base64(const std::string& bytes) {
  static constexpr char kTable[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += kTable[(v >> 6) & 63];
    out += kTable[v & 63];
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8);
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += kTable[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

// Replaces every href="<png file>" (xlink:href or href) by a data URI so the SVG stands alone.
std::string embedImages(const std::string& svg) {
  std::string out;
  std::size_t pos = 0;
  while (true) {
    const std::size_t at = svg.find("href=\"", pos);
    if (at == std::string::npos) break;
    const std::size_t start = at + 6;
    const std::size_t end = svg.find('"', start);
    if (end == std::string::npos) break;
    out.append(svg, pos, start - pos);
    const std::string target = svg.substr(start, end - start);
    std::error_code ec;
    if (target.size() > 4 && target.compare(target.size() - 4, 4, ".png") == 0 &&
        fs::is_regular_file(target, ec))
      out += "data:image/png;base64," + base64(readFile(target));
    else
      out += target;
    pos = end;
  }
  out.append(svg, pos, std::string::npos);
  return out;
}

// `dot` from PATH (the graphviz package installs /usr/bin/dot).
std::string findDot() {
  const char* env = std::getenv("PATH");
  const std::string path = env ? env : "/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= path.size()) {
    std::size_t end = path.find(':', start);
    if (end == std::string::npos) end = path.size();
    const std::string dir = path.substr(start, end - start);
    if (!dir.empty()) {
      const std::string candidate = dir + "/dot";
      if (::access(candidate.c_str(), X_OK) == 0) return candidate;
    }
    start = end + 1;
  }
  return {};
}

Result<void> runDot(const std::string& format, const fs::path& dotFile, const fs::path& outFile,
                    const fs::path& errFile) {
  const std::string dot = findDot();
  if (dot.empty()) return fail("graphviz 'dot' was not found; install the graphviz package");
  const std::string t = "-T" + format;
  const std::string o = "-o" + outFile.string();
  const std::string in = dotFile.string();
  std::vector<char*> argv{const_cast<char*>(dot.c_str()), const_cast<char*>(t.c_str()),
                          const_cast<char*>(o.c_str()), const_cast<char*>(in.c_str()), nullptr};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, errFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, dot.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return fail("graphviz 'dot' could not be started: " + std::string(std::strerror(rc)));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return fail("graphviz 'dot' could not be waited for");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string err = readFile(errFile);
    while (!err.empty() && (err.back() == '\n' || err.back() == '\r')) err.pop_back();
    return fail("graphviz 'dot' failed: " + (err.empty() ? std::string("exit status ") +
                                                               std::to_string(WEXITSTATUS(status))
                                                         : err));
  }
  return success();
}

fs::path makeTempDir() {
  static std::atomic<int> counter{0};
  std::error_code ec;
  const fs::path base = fs::temp_directory_path(ec);
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path p = (ec ? fs::path("/tmp") : base) /
                       ("handeye-graph-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::error_code e2;
    if (fs::create_directory(p, e2)) return p;
  }
  return {};
}

}  // namespace

std::string graphDot(const Genome& g, const std::string& thumbDir) {
  const std::vector<int> active = activeNodes(g);
  const std::vector<int> selected = selectedInputs(g);
  auto image = [&](const std::string& name) {
    return thumbDir.empty() ? std::string() : thumbDir + "/" + name + ".png";
  };
  std::ostringstream edges;
  std::set<int> usedInputs;
  std::ostringstream nodes;
  for (int i : active) {
    const Node& n = g.nodes[static_cast<std::size_t>(i)];
    const cgprt::FunctionInfo& f = cgprt::functions()[n.function];
    const std::string id = "n" + std::to_string(i);
    std::string detail = paramLine(n, f.uses);
    if (f.uses & cgprt::kInputSelect) {
      const int k = selected[static_cast<std::size_t>(i)];
      detail += std::string(detail.empty() ? "" : " ") + "-> in[" + std::to_string(k) + "]";
      usedInputs.insert(k);
      edges << "  in" << k << " -> " << id << " [style=dashed];\n";
    } else {
      auto edge = [&](int con, const char* label) {
        const Source s = resolve(i, con);
        const std::string from = (s.isInput ? "in" : "n") + std::to_string(s.index);
        if (s.isInput) usedInputs.insert(s.index);
        edges << "  " << from << " -> " << id;
        if ((f.uses & cgprt::kUsesA) && (f.uses & cgprt::kUsesB)) edges << " [label=\"" << label << "\"]";
        edges << ";\n";
      };
      if (f.uses & cgprt::kUsesA) edge(n.con0, "a");
      if (f.uses & cgprt::kUsesB) edge(n.con1, "b");
    }
    nodes << "  " << id << " [label=" << box("node " + std::to_string(i) + ": " + f.name, detail, image(id), "#f4f4f4")
          << "];\n";
  }
  std::ostringstream s;
  s << "digraph filter {\n"
    << "  rankdir=BT;\n"
    << "  node [shape=plain fontname=\"Helvetica\" fontsize=10];\n"
    << "  edge [fontname=\"Helvetica\" fontsize=9 arrowsize=0.6];\n";
  for (int k : usedInputs)
    s << "  in" << k << " [label="
      << box("in[" + std::to_string(k) + "]", kChannelNames[static_cast<std::size_t>(k)], image("in" + std::to_string(k)),
             "#dde8f6")
      << "];\n";
  s << nodes.str();
  std::string thresholdText = std::string(g.inverted ? "output <= " : "output > ") + shortNumber(g.threshold);
  if (g.objects.active()) thresholdText += "; objects: " + describeObjects(g.objects);
  s << "  output [label=" << box("segmentation", thresholdText, image("output"), "#e3f4dc") << "];\n";
  if (!g.nodes.empty()) s << "  n" << g.nodes.size() - 1 << " -> output;\n";
  s << edges.str();
  if (!usedInputs.empty()) {
    s << "  { rank=min;";
    for (int k : usedInputs) s << " in" << k << ";";
    s << " }\n";
  }
  s << "  { rank=max; output; }\n}\n";
  return s.str();
}

Result<void> writeThumbnails(const Genome& g, const std::array<cv::Mat, kInputCount>& inputs,
                             const std::filesystem::path& dir, int width) {
  if (auto v = validate(g); !v) return fail("cannot draw an invalid genome: " + v.message());
  if (auto v = checkInputs(inputs); !v) return v;
  if (width < 4 || width > 4096) return fail("thumbnail width " + std::to_string(width) + " is outside [4, 4096]");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return fail("cannot create '" + dir.string() + "': " + ec.message());
  try {
    std::vector<cv::Mat> outputs;
    const cv::Mat out = runFilter(g, inputs, &outputs);
    for (int k = 0; k < kInputCount; ++k)
      if (auto w = writePngFile(dir / ("in" + std::to_string(k) + ".png"), thumbnail(inputs[static_cast<std::size_t>(k)], width)); !w)
        return w;
    for (int i : activeNodes(g))
      if (auto w = writePngFile(dir / ("n" + std::to_string(i) + ".png"), thumbnail(outputs[static_cast<std::size_t>(i)], width)); !w)
        return w;
    if (auto w = writePngFile(dir / "output.png", thumbnail(thresholdOutput(g, out), width)); !w) return w;
  } catch (const cv::Exception& e) {
    return fail(std::string("drawing the graph failed: ") + e.what());
  }
  return success();
}

Result<void> writeGraph(const Genome& g, const std::array<cv::Mat, kInputCount>& inputs,
                        const std::filesystem::path& out) {
  std::string ext = out.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".dot" && ext != ".svg" && ext != ".png")
    return fail("graph file '" + out.string() + "' must end in .dot, .svg or .png");
  if (auto v = validate(g); !v) return fail("cannot draw an invalid genome: " + v.message());
  if (auto v = checkInputs(inputs); !v) return v;
  std::error_code ec;
  const fs::path parent = out.parent_path();
  if (!parent.empty()) {
    fs::create_directories(parent, ec);
    if (ec) return fail("cannot create '" + parent.string() + "': " + ec.message());
  }

  if (ext == ".dot") {
    const std::string thumbs = out.stem().string() + "_thumbs";
    if (auto w = writeThumbnails(g, inputs, (parent.empty() ? fs::path(".") : parent) / thumbs); !w) return w;
    return writeText(out, graphDot(g, thumbs));
  }

  // Rendered formats: thumbnails and the .dot in a temporary folder, absolute image paths.
  if (findDot().empty()) return fail("graphviz 'dot' was not found; install the graphviz package");
  const fs::path tmp = makeTempDir();
  if (tmp.empty()) return fail("cannot create a temporary folder for the graph");
  auto render = [&]() -> Result<void> {
    const fs::path thumbs = tmp / "thumbs";
    if (auto w = writeThumbnails(g, inputs, thumbs); !w) return w;
    const fs::path dotFile = tmp / "graph.dot";
    if (auto w = writeText(dotFile, graphDot(g, thumbs.string())); !w) return w;
    const fs::path rendered = tmp / ("graph" + ext);
    if (auto r = runDot(ext.substr(1), dotFile, rendered, tmp / "dot.err"); !r) return r;
    std::string bytes = readFile(rendered);
    if (bytes.empty()) return fail("graphviz 'dot' wrote nothing");
    if (ext == ".svg") bytes = embedImages(bytes);
    return writeText(out, bytes);
  };
  Result<void> r = render();
  fs::remove_all(tmp, ec);
  return r;
}

}  // namespace handeye::cgp
