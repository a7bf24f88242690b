// Linear resampling onto a uniform clock: the one implementation of "where does each new
// time fall among the old ones", shared by tracking (measurements) and synth (motions).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace kinefit {

// Bound on the frames resampling may make (memory grows with them).
inline constexpr std::size_t kMaxResampledFrames = 1'000'000;

struct ResampleStep {
  double time_s = 0.0;    // t0 + f / rate_hz
  std::size_t frame = 0;  // old frame at or before time_s (never the last one)
  double fraction = 0.0;  // in [0, 1]: value = (1 − fraction)·old[frame] + fraction·old[frame + 1]
};

// The uniform clock t0 + f / rate_hz over the span of `time_s` (at least 2 increasing
// times). Throws InputError for a rate that leaves fewer than 2 frames or makes more than
// kMaxResampledFrames, saying which rate to give.
std::vector<ResampleStep> UniformResampling(std::span<const double> time_s, double rate_hz);

}  // namespace kinefit
