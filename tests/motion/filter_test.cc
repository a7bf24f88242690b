// motion/filter.h: the zero-lag Butterworth against its analytic gain (sinusoids below,
// at and above the cutoff), no phase lag, and gaps that split a trajectory.
#include "kinefit/motion/filter.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "test_util.h"

namespace kinefit {
namespace {

using kinefit::testing::ThrowsInputError;

constexpr double kRate_hz = 100.0, kCutoff_hz = 6.0;

std::vector<double> Sine(double f_hz, std::size_t n, double phase = 0.0) {
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k) x[k] = std::sin(2.0 * M_PI * f_hz * static_cast<double>(k) / kRate_hz + phase);
  return x;
}

// Amplitude and phase of `x` at f_hz by projection onto sin/cos over the middle samples
// (a whole number of periods there, away from the ends).
std::pair<double, double> AmplitudePhase(const std::vector<double>& x, double f_hz) {
  const std::size_t period = static_cast<std::size_t>(std::lround(kRate_hz / f_hz));
  const std::size_t begin = x.size() / 4, count = period * ((x.size() / 2) / period);
  double s = 0.0, c = 0.0;
  for (std::size_t k = begin; k < begin + count; ++k) {
    const double w = 2.0 * M_PI * f_hz * static_cast<double>(k) / kRate_hz;
    s += x[k] * std::sin(w);
    c += x[k] * std::cos(w);
  }
  return {2.0 * std::hypot(s, c) / static_cast<double>(count), std::atan2(c, s)};
}

TEST(Lowpass, GainIsHalfPowerAtTheCutoff) {
  EXPECT_NEAR(LowpassGain(kCutoff_hz, kCutoff_hz, kRate_hz), 1.0 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(LowpassGain(0.0, kCutoff_hz, kRate_hz), 1.0, 1e-15);
  // Far below the Nyquist frequency the digital filter is the analog one: 1/(1 + (f/fc')⁴)
  // with fc' = fc / (√2 − 1)^¼.
  const double fc_prime = kCutoff_hz / std::pow(std::sqrt(2.0) - 1.0, 0.25);
  EXPECT_NEAR(LowpassGain(2.0, kCutoff_hz, kRate_hz), 1.0 / (1.0 + std::pow(2.0 / fc_prime, 4)), 2e-3);
}

TEST(Lowpass, SinusoidsPassOrStopAsTheAnalyticGainSays) {
  for (double f : {1.0, 4.0, 5.0, 6.25, 10.0, 20.0, 25.0}) {
    std::vector<double> x = Sine(f, 2000, 0.3);
    LowpassInPlace(x, kCutoff_hz, kRate_hz);
    const auto [amplitude, phase] = AmplitudePhase(x, f);
    EXPECT_NEAR(amplitude, LowpassGain(f, kCutoff_hz, kRate_hz), 2e-3) << f << " Hz";
    if (amplitude > 0.05) EXPECT_NEAR(phase, 0.3, 1e-3) << f << " Hz: a zero-lag filter shifts nothing";
  }
  // Below the cutoff almost everything passes, above almost nothing.
  std::vector<double> low = Sine(1.0, 2000), high = Sine(25.0, 2000);
  LowpassInPlace(low, kCutoff_hz, kRate_hz);
  LowpassInPlace(high, kCutoff_hz, kRate_hz);
  EXPECT_GT(AmplitudePhase(low, 1.0).first, 0.999);
  EXPECT_LT(AmplitudePhase(high, 25.0).first, 0.01);
}

TEST(Lowpass, ConstantsAndRampsPassUnchanged) {
  std::vector<double> ramp(300);
  for (std::size_t k = 0; k < ramp.size(); ++k) ramp[k] = 0.2 + 0.01 * static_cast<double>(k);
  std::vector<double> y = ramp;
  LowpassInPlace(y, kCutoff_hz, kRate_hz);
  for (std::size_t k = 0; k < y.size(); ++k) EXPECT_NEAR(y[k], ramp[k], 1e-9) << k;  // ends included
}

Measurements OneMarker(const std::vector<double>& x, const std::vector<bool>& valid) {
  Measurements m;
  m.sensor_names = {"M"};
  m.kinds = {SensorKind::kPosition};
  for (std::size_t k = 0; k < x.size(); ++k) {
    m.time_s.push_back(static_cast<double>(k) / kRate_hz);
    Sample s;
    s.quality = valid[k] ? 1.0 : 0.0;
    s.p_world = Vec3(x[k], -x[k], 1.0);
    m.samples.push_back(s);
  }
  return m;
}

TEST(Lowpass, AGapSplitsTheTrajectory) {
  // 0 before the gap, 1 after: filtered across the gap the step would ring into both sides.
  const std::size_t n = 200;
  std::vector<double> x(n);
  std::vector<bool> valid(n, true);
  for (std::size_t k = 0; k < n; ++k) x[k] = k < 100 ? 0.0 : 1.0;
  for (std::size_t k = 95; k < 105; ++k) valid[k] = false;
  Measurements m = OneMarker(x, valid);
  const std::string note = LowpassMarkers(m, kCutoff_hz);
  EXPECT_THAT(note, ::testing::HasSubstr("cutoff 6 Hz at 100 Hz (2 runs"));
  for (std::size_t k = 0; k < n; ++k) {
    if (!valid[k]) {
      EXPECT_FALSE(m.at(k, 0).valid());
      continue;
    }
    EXPECT_NEAR(m.at(k, 0).p_world.x(), x[k], 1e-12) << k;
    EXPECT_NEAR(m.at(k, 0).p_world.y(), -x[k], 1e-12) << k;
    EXPECT_NEAR(m.at(k, 0).p_world.z(), 1.0, 1e-12) << k;
  }
  // Without the gap the same step is smoothed: the filter does act on these samples.
  Measurements joined = OneMarker(x, std::vector<bool>(n, true));
  LowpassMarkers(joined, kCutoff_hz);
  EXPECT_GT(joined.at(99, 0).p_world.x(), 0.3);
}

TEST(Lowpass, RefusesCutoffsAboveNyquistAndUnevenFrames) {
  std::vector<double> x = Sine(1.0, 50);
  EXPECT_TRUE(ThrowsInputError([&] { LowpassInPlace(x, 60.0, kRate_hz); }, {"--lowpass 60 Hz", "below half the sample rate"}));
  Measurements m = OneMarker(x, std::vector<bool>(50, true));
  m.time_s[10] += 0.004;
  EXPECT_TRUE(ThrowsInputError([&] { LowpassMarkers(m, kCutoff_hz); }, {"evenly spaced", "frame 10"}));
}

}  // namespace
}  // namespace kinefit
