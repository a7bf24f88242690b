#include "kinefit/motion/filter.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "kinefit/common/error.h"

namespace kinefit {

namespace {

// Two passes of a 2nd-order Butterworth have gain 1/(1 + (Ω/Ωc)⁴); -3 dB at the
// requested cutoff needs Ωc = Ωt / (√2 − 1)^¼ (Winter's 0.802).
double CorrectedOmega(double cutoff_hz, double rate_hz) {
  const double omega_target = std::tan(M_PI * cutoff_hz / rate_hz);  // bilinear pre-warping
  return omega_target / std::pow(std::sqrt(2.0) - 1.0, 0.25);
}

struct Biquad {
  double b0, b1, b2, a1, a2;
};

Biquad Butterworth2(double omega_c) {
  const double k2 = omega_c * omega_c, norm = 1.0 + std::sqrt(2.0) * omega_c + k2;
  const double b0 = k2 / norm;
  return {b0, 2.0 * b0, b0, 2.0 * (k2 - 1.0) / norm, (1.0 - std::sqrt(2.0) * omega_c + k2) / norm};
}

// One pass over `x`, started in the steady state of its first value (unit DC gain).
void Pass(const Biquad& c, std::vector<double>& x) {
  double x1 = x.front(), x2 = x.front(), y1 = x.front(), y2 = x.front();
  for (double& v : x) {
    const double y = c.b0 * v + c.b1 * x1 + c.b2 * x2 - c.a1 * y1 - c.a2 * y2;
    x2 = x1;
    x1 = v;
    y2 = y1;
    y1 = y;
    v = y;
  }
}

void CheckCutoff(double cutoff_hz, double rate_hz) {
  if (!(cutoff_hz > 0.0 && cutoff_hz < 0.5 * rate_hz)) {
    throw InputError(fmt::format("--lowpass {:g} Hz: the cutoff must be above 0 and below half the sample rate ({:g} Hz "
                                 "of {:g} Hz data); 6 Hz is the usual choice for walking",
                                 cutoff_hz, 0.5 * rate_hz, rate_hz));
  }
}

}  // namespace

Measurements CropToTimeRange(const Measurements& m, double t0_s, double t1_s, bool allow_empty) {
  const std::string span = m.time_s.empty() ? std::string("no frames")
                                            : fmt::format("{:g} s to {:g} s", m.time_s.front(), m.time_s.back());
  if (!(t0_s <= t1_s)) throw InputError(fmt::format("--time-range {:g} {:g}: the start is after the end", t0_s, t1_s));
  Measurements out;
  out.sensor_names = m.sensor_names;
  out.kinds = m.kinds;
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    if (m.time_s[f] < t0_s || m.time_s[f] > t1_s) continue;
    out.time_s.push_back(m.time_s[f]);
    out.samples.insert(out.samples.end(), m.samples.begin() + static_cast<std::ptrdiff_t>(f * m.num_sensors()),
                       m.samples.begin() + static_cast<std::ptrdiff_t>((f + 1) * m.num_sensors()));
  }
  if (out.time_s.empty() && !allow_empty) {
    throw InputError(fmt::format("--time-range {:g} {:g}: no frame of the trial lies in it (the trial runs from {})", t0_s,
                                 t1_s, span));
  }
  for (const TrialEvent& e : m.events) {
    if (e.time_s >= t0_s && e.time_s <= t1_s) out.events.push_back(e);
  }
  return out;
}

double LowpassGain(double f_hz, double cutoff_hz, double rate_hz) {
  const double ratio = std::tan(M_PI * f_hz / rate_hz) / CorrectedOmega(cutoff_hz, rate_hz);
  return 1.0 / (1.0 + std::pow(ratio, 4));
}

void LowpassInPlace(std::span<double> x, double cutoff_hz, double rate_hz) {
  CheckCutoff(cutoff_hz, rate_hz);
  const std::size_t n = x.size();
  if (n < 2) return;
  // Odd reflection about each end keeps its value and slope: no start-up transient.
  const std::size_t pad = std::min(n - 1, static_cast<std::size_t>(std::ceil(6.0 * rate_hz / cutoff_hz)));
  std::vector<double> y(n + 2 * pad);
  for (std::size_t k = 0; k < pad; ++k) {
    y[pad - 1 - k] = 2.0 * x[0] - x[k + 1];
    y[pad + n + k] = 2.0 * x[n - 1] - x[n - 2 - k];
  }
  std::copy(x.begin(), x.end(), y.begin() + static_cast<std::ptrdiff_t>(pad));
  const Biquad c = Butterworth2(CorrectedOmega(cutoff_hz, rate_hz));
  Pass(c, y);
  std::reverse(y.begin(), y.end());
  Pass(c, y);
  std::reverse(y.begin(), y.end());
  std::copy(y.begin() + static_cast<std::ptrdiff_t>(pad), y.begin() + static_cast<std::ptrdiff_t>(pad + n), x.begin());
}

std::string LowpassMarkers(Measurements& m, double cutoff_hz) {
  const std::size_t nf = m.num_frames();
  if (nf < 2) return "low-pass: not applied (fewer than 2 frames)";
  const double rate_hz = m.rate_hz(), dt = 1.0 / rate_hz;
  for (std::size_t f = 1; f < nf; ++f) {
    if (std::abs(m.time_s[f] - m.time_s[f - 1] - dt) > 1e-3 * dt) {
      throw InputError(fmt::format("--lowpass needs evenly spaced frames; frame {} is {:g} s after the previous one, the "
                                   "mean step is {:g} s (resample with --rate, or leave --lowpass out)",
                                   f, m.time_s[f] - m.time_s[f - 1], dt));
    }
  }
  CheckCutoff(cutoff_hz, rate_hz);
  std::vector<double> run;
  int runs = 0;
  for (std::size_t s = 0; s < m.num_sensors(); ++s) {
    if (!MeasuresPosition(m.kinds[s])) continue;
    for (std::size_t begin = 0; begin < nf;) {
      if (!m.at(begin, s).valid()) {
        ++begin;
        continue;
      }
      std::size_t end = begin;
      while (end < nf && m.at(end, s).valid()) ++end;
      if (end - begin >= 4) {  // [begin, end): one run of valid samples, filtered alone
        ++runs;
        run.resize(end - begin);
        for (int axis = 0; axis < 3; ++axis) {
          for (std::size_t f = begin; f < end; ++f) run[f - begin] = m.at(f, s).p_world[axis];
          LowpassInPlace(run, cutoff_hz, rate_hz);
          for (std::size_t f = begin; f < end; ++f) m.at(f, s).p_world[axis] = run[f - begin];
        }
      }
      begin = end;
    }
  }
  return fmt::format("low-pass: markers filtered with a zero-lag 4th-order Butterworth, cutoff {:g} Hz at {:g} Hz "
                     "({} runs of valid samples, each on its own)",
                     cutoff_hz, rate_hz, runs);
}

}  // namespace kinefit
