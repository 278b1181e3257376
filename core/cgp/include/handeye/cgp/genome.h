#pragma once
// The CGP-IP genome (paper 000, Table II) and its plain (reference) evaluation. No Qt.

#include <handeye/common/result.h>

#include <cgpruntime.h>

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace handeye::cgp {

/// Number of program inputs: grey, R, G, B, H, S, V (handeye::imaging::Channel order).
inline constexpr int kInputCount = 7;
// Table II ranges.
inline constexpr int kIntParamMin = -16, kIntParamMax = 16;
inline constexpr int kGaborFreqMin = 0, kGaborFreqMax = 16;
inline constexpr int kGaborOrientMin = -8, kGaborOrientMax = 8;

/// One node: function, two relative connections and the parameters of Table II.
/// Connection c (>= 1) of node i reads node i - c; when i - c < 0 it reads program input
/// (c - i - 1) mod kInputCount ("beyond the genome's start they wrap to the inputs").
struct Node {
  int function = 0;  ///< index into cgprt::functions()
  int con0 = 1;     ///< connection 0 (operand a), relative: reads node i - con0 or an input
  int con1 = 1;     ///< connection 1 (operand b), relative
  double p0 = 0.0;   ///< real parameter, no limitation (kept finite)
  int p1 = 0;        ///< [-16, 16]
  int p2 = 0;        ///< [-16, 16]
  int gaborFreq = 0;    ///< [0, 16]
  int gaborOrient = 0;  ///< [-8, 8]
  bool operator==(const Node&) const = default;
};

/// A genome: the nodes (the last one is the output) plus the output threshold gene, and the
/// object filter of a final filter.
struct Genome {
  std::vector<Node> nodes;
  double threshold = 0.0;  ///< output pixel > threshold is foreground
  bool inverted = false;   ///< set when the thresholded output has MCC < 0: foreground is <=
  /// The connected components of the thresholded mask that stay foreground (cgprt::keepObjects).
  /// Not evolved: learnt once for a run's final filter (EvolveParams::objects, learnObjects());
  /// inactive (the default) keeps every component, as the paper's filters do.
  cgprt::ObjectBounds objects;
  bool operator==(const Genome&) const = default;
};

/// Where a connection points: a node index or a program input.
struct Source {
  bool isInput = false;
  int index = 0;  ///< node index or input index
};
/// Resolves connection `con` of node `node`.
Source resolve(int node, int con);

/// Indices of the active nodes (reachable from the output through the connections each
/// function actually reads: con0 when its `uses` has kUsesA, con1 when kUsesB; input-selection
/// nodes read no node), ascending. The output node (the last) is always active. Empty for an
/// empty genome. Function indices outside the table are treated as reading nothing.
std::vector<int> activeNodes(const Genome& g);

/// For every node, the program input an active input-selection node (INP / INPP / SKIP)
/// returns, or -1 (other functions, inactive nodes). The input pointer depends on the genome
/// only, so exports fold these nodes to `in[k]`. See runFilter for the pointer rule.
std::vector<int> selectedInputs(const Genome& g);

/// Name of function `index` in cgprt::functions(), or "?" when out of range.
std::string functionName(int index);

/// Checks ranges: at least one node, function index, connections in [1, nodes + kInputCount],
/// Table II parameter ranges, finite p0 and threshold, object bounds >= 0 with min <= max (a
/// max may be infinite, a min not). Message names the node and gene, e.g.
/// "node 3: p1 = 40 is outside [-16, 16]", "node 0: con1 = 0 is outside [1, 57]",
/// "node 5: p0 is not finite", "threshold is not finite", "the genome has no nodes",
/// "objects: minArea 40 is above maxArea 20", "objects: minWidth is negative or not finite",
/// "objects: grow 20 is outside [-16, 16]".
Result<void> validate(const Genome& g);

/// Serialises to JSON with function *names* (not indices): {"format":"handeye-cgp-genome",
/// "version":1,"threshold":..,"inverted":..,"nodes":[{"f":"gauss","c0":1,"c1":3,"p0":..,
/// "p1":..,"p2":..,"gf":..,"go":..},...]}. A genome with an active object filter is version 2
/// and adds "objects":{"minArea":..,"maxElongation":..} with its bounds that drop anything (so
/// a reader of version 1 refuses it instead of ignoring the filter); one whose object filter
/// grows or shrinks the mask is version 3 and adds "grow" there.
std::string toJson(const Genome& g);
/// Parses and validates. Errors: "genome JSON is truncated or malformed: <parser message>",
/// "genome JSON is not an object", "genome JSON has format 'x', expected 'handeye-cgp-genome'",
/// "genome JSON version 4 is not supported (this handeye reads versions 1 to 3)", "genome
/// JSON: field 'objects' is not an object", "genome JSON: objects has unknown bound 'minFoo'",
/// "genome JSON: objects.minArea is not a number", "genome JSON version 2 has a growing object
/// filter ('objects.grow' needs version 3)", "genome JSON: objects.grow is not an integer",
/// "genome JSON has no
/// field 'nodes'", "node 2 has no field 'p1'", "node 2: field 'p1' is not an integer",
/// "node 7 has unknown function 'foo'", and validate()'s messages for out-of-range genes.
Result<Genome> fromJson(const std::string& json);

/// Plain reference evaluation (no caching): evaluates the active nodes forward on one image's
/// inputs (CV_32FC1, all one size) and returns the output node's image (CV_32FC1).
/// When `nodeOutputs` is given it receives every node's image (empty for inactive nodes).
/// The genome must be valid (validate()); inputs must be non-empty. These are THE semantics
/// (the fast evaluator and exported programs match them bit for bit):
/// - active nodes run in ascending index order; a connection resolves with resolve();
/// - input pointer: ptr = 0 at the start of every image; an active INP node returns
///   input[ptr] then ptr = (ptr + 1) mod 7; INPP returns input[ptr] then ptr = (ptr - 1) mod 7;
///   SKIP sets ptr = (ptr + p1) mod 7 (non-negative remainder) then returns input[ptr];
///   inactive input-selection nodes do not move the pointer;
/// - any other function f: a = source of con0 when f reads a (kUsesA), else inputs[0] (a only
///   carries the size, e.g. for "const"); b = source of con1 when f reads b (kUsesB), else a;
///   the node's image is cgprt::apply(f, a, b, params) with a fresh dst and Scratch;
/// - the returned image is never shared with an input (an input-selection output is cloned).
/// `inputs` are CV_32FC1 planes (cgprt::splitInputs) or compact CV_8UC1 ones
/// (cgprt::splitInputs8, as Sample holds them), converted here with cgprt::inputToFloat.
cv::Mat runFilter(const Genome& g, const std::array<cv::Mat, kInputCount>& inputs,
                  std::vector<cv::Mat>* nodeOutputs = nullptr);
/// The CV_32FC1 form of input planes (cgprt::inputToFloat on each: float planes are shared).
std::array<cv::Mat, kInputCount> floatInputs(const std::array<cv::Mat, kInputCount>& planes);
/// Thresholds a filter output with the genome's threshold / inversion into a 0/255 CV_8UC1 mask:
/// pixel v is foreground (255) when double(v) > threshold, or double(v) <= threshold when
/// inverted; then the genome's object filter clears the components it does not keep
/// (cgprt::keepObjects). `output` must be CV_32FC1 (asserts); an empty output gives an empty mask.
cv::Mat thresholdOutput(const Genome& g, const cv::Mat& output);

}  // namespace handeye::cgp
