// A fused-multiply-add throughput probe: the single-thread float FMA peak of
// this CPU as the compiler targets it, measured in the same process as the
// benchmark it normalises (flop_efficiency = achieved GFLOP/s / this peak).
#pragma once

namespace prism {

// Runs independent FMA chains for about `seconds` (best of three) and returns GFLOP/s
// (one FMA = 2 FLOPs).
double MeasurePeakGflops(double seconds = 0.2);

}  // namespace prism
