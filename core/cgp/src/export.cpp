#include <handeye/cgp/export.h>
#include <handeye/cgp/objects.h>

#include "embeddedruntime.h"

#include <cgpruntime.h>

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <array>
#include <atomic>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string_view>

namespace handeye::cgp {
namespace {

namespace fs = std::filesystem;

constexpr const char* kMarkerFile = ".handeye-export";
constexpr const char* kMarkerText = "handeye-cgp-export 1\n";
constexpr std::array<const char*, kInputCount> kChannelNames{"grey", "red",        "green", "blue",
                                                             "hue",  "saturation", "value"};

// Shortest text that reads back as exactly `v` (std::to_chars round-trip guarantee), written
// so that it is a C++ double literal ("3.0", not "3").
std::string doubleLiteral(double v) {
  std::array<char, 64> buf{};
  auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  std::string s(buf.data(), ec == std::errc() ? end : buf.data());
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

// Free text for a // comment: line breaks would end the comment and leak into the code.
std::string oneLine(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

std::string inputRef(int k) { return "in[" + std::to_string(k) + "]"; }

bool isIdentifierStart(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }
bool isIdentifierChar(char c) { return isIdentifierStart(c) || (c >= '0' && c <= '9') || c == '_'; }

bool isReservedWord(std::string_view s) {
  static constexpr std::array<std::string_view, 60> kWords{
      "alignas", "alignof", "and", "asm", "auto", "bool", "break", "case", "catch", "char",
      "class", "const", "constexpr", "continue", "default", "delete", "do", "double", "else",
      "enum", "explicit", "export", "extern", "false", "float", "for", "friend", "goto", "if",
      "inline", "int", "long", "namespace", "new", "not", "operator", "or", "private",
      "protected", "public", "return", "short", "signed", "sizeof", "static", "struct",
      "switch", "template", "this", "throw", "true", "try", "typedef", "union", "unsigned",
      "using", "virtual", "void", "volatile", "while"};
  for (std::string_view w : kWords)
    if (w == s) return true;
  // Names the generated code itself uses at namespace scope.
  return s == "cv" || s == "std" || s == "cgprt" || s == "main";
}

Result<void> checkOptions(const ExportOptions& o) {
  const auto nameOk = [](const std::string& s) {
    if (s.empty() || s.size() > 64 || !isIdentifierStart(s[0])) return false;
    for (char c : s)
      if (!isIdentifierChar(c) && c != '-') return false;
    return true;
  };
  if (!nameOk(o.name))
    return fail("export name '" + o.name +
                "' must start with a letter and hold only letters, digits, '_' and '-' (at most 64)");
  bool classOk = !o.className.empty() && (isIdentifierStart(o.className[0]) || o.className[0] == '_');
  for (char c : o.className) classOk = classOk && isIdentifierChar(c);
  if (!classOk || isReservedWord(o.className))
    return fail("export class name '" + o.className + "' is not a usable C++ identifier");
  if (o.working.width < 0 || o.working.height < 0 || (o.working.width == 0) != (o.working.height == 0))
    return fail("export working size " + std::to_string(o.working.width) + "x" +
                std::to_string(o.working.height) + " must be positive in both dimensions or 0x0");
  return success();
}

// The parameter initialiser for a node: only the genes its function reads, in Params order.
std::string paramsText(const Node& n, unsigned uses) {
  std::vector<std::string> parts;
  if (uses & cgprt::kUsesP0) parts.push_back(".p0 = " + doubleLiteral(n.p0));
  if (uses & cgprt::kUsesP1) parts.push_back(".p1 = " + std::to_string(n.p1));
  if (uses & cgprt::kUsesP2) parts.push_back(".p2 = " + std::to_string(n.p2));
  if (uses & cgprt::kUsesGaborFreq) parts.push_back(".gaborFreq = " + std::to_string(n.gaborFreq));
  if (uses & cgprt::kUsesGaborOrient)
    parts.push_back(".gaborOrient = " + std::to_string(n.gaborOrient));
  std::string s = "{";
  for (std::size_t i = 0; i < parts.size(); ++i) s += (i ? ", " : "") + parts[i];
  return s + "}";
}

// A bound as C++: a literal, or the runtime's "no bound".
std::string boundLiteral(double v) {
  return std::isinf(v) ? std::string("cgprt::ObjectBounds::kNone") : doubleLiteral(v);
}

// The header's kObjects constant when the genome has an object filter, else nothing.
std::string objectsDeclaration(const Genome& g) {
  if (!g.objects.active()) return {};
  const cgprt::ObjectBounds& b = g.objects;
  std::ostringstream s;
  s << "  /// The object filter: a connected component of the thresholded mask stays foreground\n"
    << "  /// when its area, width and elongation lie in these closed intervals; what is kept then\n"
    << "  /// grows by the last value in pixels (shrinks when negative; cgprt::keepObjects).\n"
    << "  static constexpr cgprt::ObjectBounds kObjects{" << boundLiteral(b.minArea) << ", "
    << boundLiteral(b.maxArea) << ", " << boundLiteral(b.minWidth) << ", " << boundLiteral(b.maxWidth) << ", "
    << boundLiteral(b.minElongation) << ", " << boundLiteral(b.maxElongation) << ", " << b.grow << "};\n";
  return s.str();
}

std::string filterHeader(const Genome& g, const ExportOptions& o) {
  std::ostringstream s;
  s << "#pragma once\n"
    << "// " << o.name << ": a CGP-IP image filter evolved with handeye. Generated file; see\n"
    << "// README.md. Depends on OpenCV and cgpruntime.h only.\n\n"
    << "#include <opencv2/core.hpp>\n\n"
    << (g.objects.active() ? "#include \"cgpruntime.h\"\n\n" : "")
    << "#include <array>\n\n"
    << "/// The evolved filter" << (o.source.empty() ? std::string() : " (" + oneLine(o.source) + ")")
    << ".\n"
    << "class " << o.className << " {\n public:\n"
    << "  /// Size the filter was evolved at; 0 x 0 means each image's own size.\n"
    << "  static constexpr int kWorkingWidth = " << o.working.width << ";\n"
    << "  /// See kWorkingWidth.\n"
    << "  static constexpr int kWorkingHeight = " << o.working.height << ";\n"
    << "  /// An output pixel > kThreshold is foreground (<= when kInverted).\n"
    << "  static constexpr double kThreshold = " << doubleLiteral(g.threshold) << ";\n"
    << "  /// Set when evolution found the inverted output the better segmentation.\n"
    << "  static constexpr bool kInverted = " << (g.inverted ? "true" : "false") << ";\n"
    << objectsDeclaration(g) << "\n"
    << "  /// The evolved program on the seven inputs in[0]..in[6] = grey, red, green, blue, hue,\n"
    << "  /// saturation, value (CV_32FC1 in [0, 255], one size; see cgprt::splitInputs).\n"
    << "  /// Returns the CV_32FC1 filter output.\n"
    << "  static cv::Mat run(const std::array<cv::Mat, 7>& in);\n"
    << "  /// 0/255 CV_8UC1 mask of a filter output: output > kThreshold (<= when kInverted)"
    << (g.objects.active() ? ",\n  /// then the connected components kObjects does not keep are cleared (and what is kept\n  /// grows or shrinks by kObjects.grow pixels).\n" : ".\n")
    << "  static cv::Mat threshold(const cv::Mat& output);\n"
    << "  /// Whole pipeline on an 8-bit grey, BGR or BGRA image: inputs at the working size,\n"
    << "  /// run, threshold. `maskWorking` is at the working size, `mask` at the image's size\n"
    << "  /// (nearest-neighbour up-sampling); `output` (if given) receives the float output.\n"
    << "  /// Empty masks when the image is empty.\n"
    << "  static void segment(const cv::Mat& image, cv::Mat& maskWorking, cv::Mat& mask,\n"
    << "                      cv::Mat* output = nullptr);\n"
    << "};\n";
  return s.str();
}

}  // namespace

std::string exportedFilterSource(const Genome& g, const ExportOptions& o) {
  const std::vector<int> active = activeNodes(g);
  const std::vector<int> selected = selectedInputs(g);
  // What each active node is called in the code: "nodeN", or "in[k]" for a folded
  // input-selection node (its choice depends on the genome only).
  std::vector<std::string> ref(g.nodes.size());
  std::ostringstream body;
  for (int i : active) {
    const std::size_t k = static_cast<std::size_t>(i);
    const Node& n = g.nodes[k];
    const cgprt::FunctionInfo& f = cgprt::functions()[n.function];
    if (f.uses & cgprt::kInputSelect) {
      ref[k] = inputRef(selected[k]);
      body << "  // node " << i << ": " << f.name << " selects " << ref[k] << " ("
           << kChannelNames[static_cast<std::size_t>(selected[k])] << ")\n";
      continue;
    }
    std::vector<std::string> readInputs;
    auto source = [&](int con) {
      const Source s = resolve(i, con);
      if (s.isInput) {
        readInputs.push_back(inputRef(s.index) + " " + kChannelNames[static_cast<std::size_t>(s.index)]);
        return inputRef(s.index);
      }
      const std::string& r = ref[static_cast<std::size_t>(s.index)];
      if (r.rfind("in[", 0) == 0) {
        const int input = selected[static_cast<std::size_t>(s.index)];
        readInputs.push_back(r + " " + kChannelNames[static_cast<std::size_t>(input)]);
      }
      return r;
    };
    ref[k] = "node" + std::to_string(i);
    body << "  const cv::Mat " << ref[k] << " = ";
    const std::string params = paramsText(n, f.uses);
    if (std::string_view(f.name) == "const") {
      body << "cgprt::fn::constant(in[0].size(), " << params << ");";
    } else {
      // Same operand rule as runFilter: a from con0 (or in[0] when unread), b from con1 (or a).
      const std::string a = (f.uses & cgprt::kUsesA) ? source(n.con0) : std::string("in[0]");
      body << "cgprt::fn::" << f.name << "(" << a;
      if (f.uses & cgprt::kUsesB) body << ", " << source(n.con1);
      body << ", " << params << ");";
    }
    if (!readInputs.empty()) {
      body << "  //";
      for (std::size_t r = 0; r < readInputs.size(); ++r) body << (r ? "," : "") << " " << readInputs[r];
    }
    body << "\n";
  }
  const std::string& out = ref.back();
  const bool outIsInput = out.rfind("in[", 0) == 0;

  std::ostringstream s;
  s << "// " << o.name << ": generated by handeye from genome.json (" << active.size() << " of "
    << g.nodes.size() << " nodes active; one line per active node).\n"
    << "#include \"filter.h\"\n\n#include \"cgpruntime.h\"\n\n#include <opencv2/imgproc.hpp>\n\n"
    << "// in[0] grey, in[1] red, in[2] green, in[3] blue, in[4] hue, in[5] saturation, in[6] value\n"
    << "cv::Mat " << o.className << "::run(const std::array<cv::Mat, 7>& in) {\n"
    << body.str() << "  return " << out << (outIsInput ? ".clone()" : "") << ";\n}\n\n"
    << "cv::Mat " << o.className << "::threshold(const cv::Mat& output) {\n"
    << "  cv::Mat mask(output.size(), CV_8UC1);\n"
    << "  for (int y = 0; y < output.rows; ++y) {\n"
    << "    const float* src = output.ptr<float>(y);\n"
    << "    unsigned char* dst = mask.ptr<unsigned char>(y);\n"
    << "    for (int x = 0; x < output.cols; ++x) {\n"
    << "      const bool above = static_cast<double>(src[x]) > kThreshold;\n"
    << "      dst[x] = (above != kInverted) ? 255 : 0;\n"
    << "    }\n  }\n"
    << (g.objects.active() ? "  cgprt::keepObjects(mask, kObjects);\n" : "")
    << "  return mask;\n}\n\n"
    << "void " << o.className
    << "::segment(const cv::Mat& image, cv::Mat& maskWorking, cv::Mat& mask, cv::Mat* output) {\n"
    << "  maskWorking.release();\n  mask.release();\n"
    << "  if (image.empty()) return;\n"
    << "  const cv::Size working = kWorkingWidth > 0 ? cv::Size(kWorkingWidth, kWorkingHeight)\n"
    << "                                             : image.size();\n"
    << "  std::array<cv::Mat, 7> in;\n"
    << "  cgprt::splitInputs(image, working, in);\n"
    << "  if (in[0].empty()) return;\n"
    << "  const cv::Mat out = run(in);\n"
    << "  maskWorking = threshold(out);\n"
    << "  if (maskWorking.size() == image.size())\n"
    << "    mask = maskWorking;\n"
    << "  else\n"
    << "    cv::resize(maskWorking, mask, image.size(), 0, 0, cv::INTER_NEAREST);\n"
    << "  if (output) *output = out;\n"
    << "}\n";
  return s.str();
}

namespace {

std::string mainSource(const ExportOptions& o) {
  std::ostringstream s;
  s << "// " << o.name << ": runs the exported filter on image files. Generated by handeye; see\n"
    << "// README.md.\n"
    << "#include \"filter.h\"\n\n#include \"cgpruntime.h\"\n\n#include <opencv2/imgcodecs.hpp>\n\n"
    << "#include <cctype>\n#include <cstdint>\n#include <filesystem>\n#include <fstream>\n#include <iostream>\n"
    << "#include <string>\n#include <vector>\n\n"
    << "namespace {\n\n"
    << "constexpr const char* kName = \"" << o.name << "\";\n\n"
    << "void usage(std::ostream& out) {\n"
    << "  out << \"usage: \" << kName << \" [--raw] OUT_DIR IMAGE...\\n\"\n"
    << "      << \"writes OUT_DIR/<stem>.png, the 0/255 mask at the image's size, and\\n\"\n"
    << "      << \"OUT_DIR/<stem>_working.png at the working size when that differs;\\n\"\n"
    << "      << \"--raw also writes OUT_DIR/<stem>.f32, the float filter output\\n\";\n"
    << "}\n\n"
    << "// <stem>.f32: int32 width, int32 height, then width*height float32 row by row (host order).\n"
    << "bool writeRaw(const std::filesystem::path& path, const cv::Mat& output) {\n"
    << "  std::ofstream f(path, std::ios::binary);\n"
    << "  const std::int32_t size[2] = {output.cols, output.rows};\n"
    << "  f.write(reinterpret_cast<const char*>(size), sizeof size);\n"
    << "  for (int y = 0; y < output.rows; ++y)\n"
    << "    f.write(reinterpret_cast<const char*>(output.ptr<float>(y)),\n"
    << "            static_cast<std::streamsize>(output.cols * sizeof(float)));\n"
    << "  return static_cast<bool>(f);\n"
    << "}\n\n"
    << "bool writePng(const std::filesystem::path& path, const cv::Mat& mask) {\n"
    << "  try {\n"
    << "    return cv::imwrite(path.string(), mask);\n"
    << "  } catch (const cv::Exception&) {\n"
    << "    return false;\n"
    << "  }\n"
    << "}\n\n"
    << "// As handeye reads files: any depth and colour, upright by EXIF; a multi-page TIFF (an\n"
    << "// image stack) page by page. Throws cv::Exception as imread may.\n"
    << "std::vector<cv::Mat> readPages(const std::string& path) {\n"
    << "  const int flags = cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR;\n"
    << "  std::string ext = std::filesystem::path(path).extension().string();\n"
    << "  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));\n"
    << "  std::vector<cv::Mat> pages;\n"
    << "  if ((ext == \".tif\" || ext == \".tiff\") && cv::imcount(path, cv::IMREAD_UNCHANGED) > 1 &&\n"
    << "      (!cv::imreadmulti(path, pages, flags) || pages.size() < 2))\n"
    << "    pages.clear();\n"
    << "  if (pages.empty()) pages.push_back(cv::imread(path, flags));\n"
    << "  return pages;\n"
    << "}\n\n"
    << "}  // namespace\n\n"
    << "int main(int argc, char** argv) {\n"
    << "  bool raw = false;\n"
    << "  std::vector<std::string> args;\n"
    << "  for (int i = 1; i < argc; ++i) {\n"
    << "    const std::string a = argv[i];\n"
    << "    if (a == \"--help\" || a == \"-h\") {\n"
    << "      usage(std::cout);\n"
    << "      return 0;\n"
    << "    }\n"
    << "    if (a == \"--raw\")\n"
    << "      raw = true;\n"
    << "    else\n"
    << "      args.push_back(a);\n"
    << "  }\n"
    << "  if (args.size() < 2) {\n"
    << "    usage(std::cerr);\n"
    << "    return 2;\n"
    << "  }\n"
    << "  const std::filesystem::path outDir = args[0];\n"
    << "  std::error_code ec;\n"
    << "  std::filesystem::create_directories(outDir, ec);\n"
    << "  if (ec) {\n"
    << "    std::cerr << kName << \": cannot create '\" << outDir.string() << \"': \" << ec.message() << \"\\n\";\n"
    << "    return 1;\n"
    << "  }\n"
    << "  int failed = 0;\n"
    << "  for (std::size_t i = 1; i < args.size(); ++i) {\n"
    << "    const std::string& path = args[i];\n"
    << "    std::vector<cv::Mat> pages;\n"
    << "    try {\n"
    << "      pages = readPages(path);\n"
    << "    } catch (const cv::Exception& e) {\n"
    << "      std::cerr << kName << \": image '\" << path << \"': \" << e.what() << \"\\n\";\n"
    << "      ++failed;\n"
    << "      continue;\n"
    << "    }\n"
    << "    const std::string fileStem = std::filesystem::path(path).stem().string();\n"
    << "    const int count = static_cast<int>(pages.size());\n"
    << "    for (int page = 0; page < count; ++page) {\n"
    << "      // A stack's masks are named <stem>_001 on, as handeye names its pages.\n"
    << "      const std::string stem = cgprt::pageName(fileStem, page, count);\n"
    << "      const std::string what = path + (count > 1 ? \"' page \" + std::to_string(page + 1) : \"'\");\n"
    << "      cv::Mat image, maskWorking, mask, output;\n"
    << "      try {\n"
    << "        image = cgprt::toEightBit(pages[static_cast<std::size_t>(page)]);\n"
    << "        if (!image.empty()) " << o.className << "::segment(image, maskWorking, mask, &output);\n"
    << "      } catch (const cv::Exception& e) {\n"
    << "        std::cerr << kName << \": image '\" << what << \": \" << e.what() << \"\\n\";\n"
    << "        ++failed;\n"
    << "        continue;\n"
    << "      }\n"
    << "      if (image.empty() || maskWorking.empty()) {\n"
    << "        std::cerr << kName << \": image '\" << what << \" does not decode\\n\";\n"
    << "        ++failed;\n"
    << "        continue;\n"
    << "      }\n"
    << "      bool ok = writePng(outDir / (stem + \".png\"), mask);\n"
    << "      if (mask.size() != maskWorking.size())\n"
    << "        ok = writePng(outDir / (stem + \"_working.png\"), maskWorking) && ok;\n"
    << "      if (raw) ok = writeRaw(outDir / (stem + \".f32\"), output) && ok;\n"
    << "      if (!ok) {\n"
    << "        std::cerr << kName << \": cannot write the results of '\" << what << \" to '\"\n"
    << "                  << outDir.string() << \"'\\n\";\n"
    << "        ++failed;\n"
    << "        continue;\n"
    << "      }\n"
    << "      std::cout << path << (count > 1 ? \" page \" + std::to_string(page + 1) : std::string()) << \": \"\n"
    << "                << cv::countNonZero(mask) << \" of \" << mask.total()\n"
    << "                << \" pixels foreground\\n\";\n"
    << "    }\n"
    << "  }\n"
    << "  return failed ? 1 : 0;\n"
    << "}\n";
  return s.str();
}

std::string cmakeSource(const ExportOptions& o) {
  std::ostringstream s;
  s << "# " << o.name << ": stand-alone build of an exported handeye filter (OpenCV only).\n"
    << "cmake_minimum_required(VERSION 3.16)\n"
    << "project(" << o.name << " LANGUAGES CXX)\n\n"
    << "if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)\n"
    << "  set(CMAKE_BUILD_TYPE Release CACHE STRING \"Build type\" FORCE)\n"
    << "endif()\n"
    << "set(CMAKE_CXX_STANDARD 20)\n"
    << "set(CMAKE_CXX_STANDARD_REQUIRED ON)\n"
    << "set(CMAKE_CXX_EXTENSIONS OFF)\n\n"
    << "# Explicit components: on some distributions highgui links another Qt.\n"
    << "find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs video features2d)\n\n"
    << "# The filter as a library a robot program can link; main.cpp is only the command line.\n"
    << "add_library(" << o.name << "_filter STATIC filter.cpp cgpruntime.cpp)\n"
    << "target_include_directories(" << o.name << "_filter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})\n"
    << "target_link_libraries(" << o.name
    << "_filter PUBLIC opencv_core opencv_imgproc opencv_video opencv_features2d)\n\n"
    << "add_executable(" << o.name << " main.cpp)\n"
    << "target_link_libraries(" << o.name << " PRIVATE " << o.name << "_filter opencv_imgcodecs)\n";
  return s.str();
}

// The README's line on the object filter, or nothing.
std::string objectsReadme(const Genome& g) {
  if (!g.objects.active()) return {};
  return "- object filter: keeps the 8-connected components of the thresholded mask with " + describeObjects(g.objects) +
         " (area and width in pixels, elongation >= 1, growth in pixels of city-block distance; see filter.h's "
         "kObjects)\n";
}

std::string readmeSource(const Genome& g, const ExportOptions& o) {
  const std::vector<int> active = activeNodes(g);
  std::ostringstream s;
  s << "# " << o.name << "\n\n"
    << "An image filter evolved with handeye by Cartesian Genetic Programming for Image Processing\n"
    << "(CGP-IP). It segments an image into foreground (255) and background (0).\n\n";
  if (!o.source.empty()) s << "Source: " << o.source << "\n\n";
  s << "- " << active.size() << " of " << g.nodes.size() << " nodes active\n"
    << "- working size: "
    << (o.working.width > 0 ? std::to_string(o.working.width) + " x " + std::to_string(o.working.height)
                            : std::string("each image's own size"))
    << "\n"
    << "- threshold: output " << (g.inverted ? "<=" : ">") << " " << doubleLiteral(g.threshold)
    << " is foreground\n"
    << objectsReadme(g) << "\n";
  if (!o.scores.empty()) {
    s << "## Scores\n\n| measure | value |\n|---|---|\n";
    for (const auto& [k, v] : o.scores) s << "| " << k << " | " << v << " |\n";
    s << "\n";
  }
  s << "## Build\n\nNeeds CMake >= 3.16, a C++20 compiler and OpenCV 4 (core, imgproc, imgcodecs,\n"
    << "video, features2d). Nothing else.\n\n"
    << "```sh\ncmake -S . -B build -DCMAKE_BUILD_TYPE=Release\ncmake --build build -j2\n```\n\n"
    << "## Run\n\n```sh\nbuild/" << o.name << " [--raw] OUT_DIR IMAGE...\n```\n\n"
    << "Each image is read as handeye imports it (`cgprt::toEightBit` of `cv::imread` with\n"
    << "`IMREAD_ANYDEPTH | IMREAD_ANYCOLOR`: upright by its EXIF orientation, 16-bit and float\n"
    << "files scaled to 8 bits, the alpha dropped), resized to the working size (INTER_AREA), split into\n"
    << "the seven inputs grey, red, green, blue, hue, saturation, value, filtered and\n"
    << "thresholded. `OUT_DIR/<stem>.png` is the 0/255 mask at the image's size (up-sampled\n"
    << "with nearest neighbour from the working size); `OUT_DIR/<stem>_working.png` is the mask\n"
    << "at the working size when the sizes differ. `--raw` also writes `OUT_DIR/<stem>.f32`, the\n"
    << "float filter output at the working size: int32 width, int32 height, then the floats row\n"
    << "by row. A multi-page TIFF (an image stack) is filtered page by page, its results named\n"
    << "`<stem>_001` on (`cgprt::pageName`), as handeye names the pages it imports. These are\n"
    << "exactly the results handeye computes for the same image.\n\n"
    << "## Use in a program\n\nLink the `" << o.name << "_filter` library and call\n"
    << "`" << o.className << "::segment(image, maskWorking, mask)`, or `" << o.className
    << "::run(inputs)` on inputs from `cgprt::splitInputs`.\n\n"
    << "## Files\n\n"
    << "- `filter.h`, `filter.cpp`: the evolved program, one line per active node\n"
    << "- `cgpruntime.h`, `cgpruntime.cpp`: the CGP-IP function set, identical to handeye's\n"
    << "- `main.cpp`: the command line above\n"
    << "- `genome.json`: the genome (handeye can import it again)\n";
  return s.str();
}

Result<void> writeFile(const fs::path& path, std::string_view text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) return fail("cannot write '" + path.string() + "'");
  f.write(text.data(), static_cast<std::streamsize>(text.size()));
  f.close();
  if (!f) return fail("cannot write '" + path.string() + "'");
  return success();
}

}  // namespace

std::string embeddedRuntimeHeader() { return std::string(detail::embeddedRuntimeHeader()); }
std::string embeddedRuntimeSource() { return std::string(detail::embeddedRuntimeSource()); }

Result<void> exportFilter(const Genome& g, const std::filesystem::path& dirIn,
                          const ExportOptions& options) {
  if (auto v = validate(g); !v) return fail("cannot export an invalid genome: " + v.message());
  if (auto v = checkOptions(options); !v) return v;
  if (dirIn.empty()) return fail("export folder is empty");

  std::error_code ec;
  fs::path dir = fs::absolute(dirIn, ec).lexically_normal();
  if (ec) return fail("export folder '" + dirIn.string() + "': " + ec.message());
  if (dir.filename().empty()) dir = dir.parent_path();
  const std::string shown = dirIn.string();

  const bool exists = fs::exists(dir, ec);
  bool previous = false;
  if (exists) {
    if (!fs::is_directory(dir, ec)) return fail("'" + shown + "' exists and is not a folder");
    previous = fs::is_regular_file(dir / kMarkerFile, ec);
    const bool empty = fs::is_empty(dir, ec);
    if (!empty && !previous)
      return fail("'" + shown + "' is not empty and is not a handeye export; choose an empty or new folder");
    if (previous && !options.overwrite)
      return fail("'" + shown + "' already holds an export; set overwrite to replace it");
  }
  const fs::path parent = dir.parent_path();
  fs::create_directories(parent, ec);
  if (ec) return fail("cannot create '" + parent.string() + "': " + ec.message());

  static std::atomic<int> counter{0};
  const std::string tag = std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const fs::path tmp = parent / ("." + dir.filename().string() + ".tmp-" + tag);
  fs::remove_all(tmp, ec);
  if (!fs::create_directory(tmp, ec) || ec)
    return fail("cannot create '" + tmp.string() + "': " + (ec ? ec.message() : "it exists"));

  auto writeAll = [&]() -> Result<void> {
    const std::string genomeJson = nlohmann::json::parse(toJson(g)).dump(2) + "\n";
    const std::pair<const char*, std::string> files[] = {
        {"filter.h", filterHeader(g, options)},
        {"filter.cpp", exportedFilterSource(g, options)},
        {"cgpruntime.h", embeddedRuntimeHeader()},
        {"cgpruntime.cpp", embeddedRuntimeSource()},
        {"main.cpp", mainSource(options)},
        {"CMakeLists.txt", cmakeSource(options)},
        {"genome.json", genomeJson},
        {"README.md", readmeSource(g, options)},
        {kMarkerFile, kMarkerText},
    };
    for (const auto& [name, text] : files) {
      if (auto w = writeFile(tmp / name, text); !w) return w;
    }
    return success();
  };
  if (auto w = writeAll(); !w) {
    fs::remove_all(tmp, ec);
    return w;
  }

  if (exists) {
    // Move the old folder aside first so that a failed rename can put it back.
    const fs::path old = parent / ("." + dir.filename().string() + ".old-" + tag);
    fs::rename(dir, old, ec);
    if (ec) {
      fs::remove_all(tmp, ec);
      return fail("cannot replace '" + shown + "'");
    }
    fs::rename(tmp, dir, ec);
    if (ec) {
      const std::string why = ec.message();
      fs::rename(old, dir, ec);
      fs::remove_all(tmp, ec);
      return fail("cannot move the export into '" + shown + "': " + why);
    }
    fs::remove_all(old, ec);
  } else {
    fs::rename(tmp, dir, ec);
    if (ec) {
      const std::string why = ec.message();
      fs::remove_all(tmp, ec);
      return fail("cannot move the export into '" + shown + "': " + why);
    }
  }
  return success();
}

}  // namespace handeye::cgp
