#pragma once
// The kernels of engine version 1 that engine 2 has since made faster (with the same bits):
// kept here, as they were, so that bench_cgp's `v1` runs engine 1's code and its ratio counts
// those speed-ups too. Every other function still runs engine 1's code through
// cgprt::FunctionInfo::kernel (sanitising every result, as engine 1 did).

#include <cgpruntime.h>

namespace handeye::cgp::v1 {

/// The kernel engine version 1 ran for function `index` (not an input-selection one).
cgprt::Kernel kernel(int index);

}  // namespace handeye::cgp::v1
