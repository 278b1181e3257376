#pragma once
// The kernels of engine version 1 that engine 2 has since made faster (with the same bits):
// kept here, as they were, with engine 1's sanitising pass, so that bench_cgp's `v1` runs
// engine 1's code and its ratio counts those speed-ups too. Every other function runs engine 1's
// code through cgprt::FunctionInfo::kernel, which sanitises every result as engine 1 did but with
// today's sanitize() (it reads a row before it writes one): v1 is that much faster than engine 1
// was, and the ratio understates.

#include <cgpruntime.h>

namespace handeye::cgp::v1 {

/// The kernel engine version 1 ran for function `index` (not an input-selection one).
cgprt::Kernel kernel(int index);

}  // namespace handeye::cgp::v1
