#include "kinefit/math/resample.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "kinefit/common/error.h"

namespace kinefit {

std::vector<ResampleStep> UniformResampling(std::span<const double> time_s, double rate_hz) {
  if (time_s.size() < 2) throw std::logic_error("UniformResampling needs at least 2 frames");
  const double t0 = time_s.front(), duration_s = time_s.back() - t0;
  const double n = std::floor(duration_s * rate_hz + 1e-9) + 1.0;
  if (n < 2.0) {
    throw InputError(fmt::format("--rate {:g} Hz gives 1 frame over the trial's {:g} s: give at least {:g} Hz", rate_hz,
                                 duration_s, 1.0 / duration_s));
  }
  if (n > static_cast<double>(kMaxResampledFrames)) {
    throw InputError(fmt::format("--rate {:g} Hz over the trial's {:g} s would make {:.0f} frames, more than the {} "
                                 "kinefit resamples to: give at most {:g} Hz",
                                 rate_hz, duration_s, n, kMaxResampledFrames,
                                 std::floor((kMaxResampledFrames - 1) / duration_s)));
  }
  std::vector<ResampleStep> steps(static_cast<std::size_t>(n));
  std::size_t i = 0;
  for (std::size_t f = 0; f < steps.size(); ++f) {
    const double t = t0 + static_cast<double>(f) / rate_hz;
    while (i + 2 < time_s.size() && time_s[i + 1] <= t) ++i;
    steps[f] = {t, i, std::clamp((t - time_s[i]) / (time_s[i + 1] - time_s[i]), 0.0, 1.0)};
  }
  return steps;
}

}  // namespace kinefit
