#pragma once
// An ensemble of evolved filters written as one genome: every member's active graph, its
// thresholded mask, and a majority vote. Not from paper 000 (see EvolveParams::ensemble). No Qt.

#include <handeye/cgp/genome.h>
#include <handeye/common/result.h>

#include <vector>

namespace handeye::cgp {

/// One genome whose mask is the majority vote of the members' masks: a pixel is foreground when
/// more than half of the members' thresholdOutput() masks say so. Each member contributes its
/// active nodes in their order (input-selection nodes folded into direct input connections, so
/// the input pointer never crosses members), then a threshold / thresholdInv node at the largest
/// float not above the member's threshold (cv::threshold compares in float: for float outputs
/// "v > that float" is exactly "double(v) > threshold"), then add nodes summing the 0 / 255
/// votes; the result's threshold is 255 * (members / 2) + 127.5. So runFilter + thresholdOutput
/// of the result equal the vote of the members' own masks bit for bit, and everything that
/// takes a genome (apply, export, graph) takes an ensemble. One member gives that member's
/// mask too (one threshold node). Fails on no members or an invalid member (validate()).
Result<Genome> voteGenome(const std::vector<Genome>& members);

}  // namespace handeye::cgp
