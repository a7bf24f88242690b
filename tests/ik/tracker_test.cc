// The streaming tracker (ik/tracker.h): frame by frame it gives what Track() gives, its
// running statistics equal the ones computed from a whole result, its median is within
// the histogram's stated bound, and its steps allocate nothing.
#include "kinefit/ik/tracker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "kinefit/math/units.h"
#include "kinefit/model/model_file.h"
#include "kinefit/synth/synth.h"
#include "malloc_counter.h"

namespace kinefit {
namespace {

SynthResult SitDown(const Model& model, double noise_m) {
  SynthOptions so;
  so.noise_position_m = noise_m;
  so.dropouts.push_back({"LThigh1", 0.2, 0.6});
  so.dropouts.push_back({"LThigh2", 0.3, 0.4});  // both thigh markers: the thigh's own rotation is undetermined
  return Synthesize(model, SampleBuiltinMotion("sit-down", model, 50.0), so);
}

TEST(MedianHistogram, WithinHalfAPercentOfTheExactMedian) {
  std::mt19937 rng(7);
  std::lognormal_distribution<double> solve_us(3.0, 1.0);  // a few to a few hundred µs
  for (const int n : {1, 2, 3, 10, 1001, 20000}) {
    MedianHistogram h;
    std::vector<double> v;
    for (int k = 0; k < n; ++k) {
      v.push_back(solve_us(rng));
      h.Add(v.back());
    }
    std::sort(v.begin(), v.end());
    const double exact = v[v.size() / 2];  // the rank summary.json always reported
    EXPECT_NEAR(h.Median(), exact, 0.005 * exact) << n << " values";
    EXPECT_EQ(h.count(), static_cast<std::uint64_t>(n));
  }
  MedianHistogram empty;
  EXPECT_EQ(empty.Median(), 0.0);
  MedianHistogram tiny;  // below the range: the first bin
  tiny.Add(0.0);
  EXPECT_LT(tiny.Median(), 0.011);
}

TEST(Tracker, StepByStepIsTrackAndInitializeStartsOver) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  const SynthResult data = SitDown(model, 1e-3);
  const TrackingResult whole = Track(model, data.measurements, {});
  std::vector<std::string> warnings;
  std::vector<bool> filled;
  const Measurements m = PrepareMeasurements(model, data.measurements, {}, &warnings, &filled);
  const std::size_t ns = m.num_sensors();
  Tracker tracker;
  for (int pass = 0; pass < 2; ++pass) {  // the second pass after Initialize again: nothing carried over
    tracker.Initialize(model, {});
    int underdetermined = 0;
    for (std::size_t f = 0; f < m.num_frames(); ++f) {
      const FrameResult& fr = tracker.Step({m.time_s[f], std::span<const Sample>(&m.samples[f * ns], ns), false});
      underdetermined += fr.underdetermined;
      ASSERT_EQ(fr.report.iterations, whole.frames[f].report.iterations) << "frame " << f;
      ASSERT_EQ(tracker.state().q, whole.states[f].q) << "frame " << f;
      for (std::size_t s = 0; s < ns; ++s) {
        ASSERT_EQ(tracker.position_error_m()[s], whole.position_error_m(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(s)));
      }
    }
    EXPECT_GT(underdetermined, 0) << "the dropouts leave the left thigh without markers";
    const TrackingSummary summary = tracker.Finish();
    EXPECT_EQ(summary.stats.frames, m.num_frames());
    EXPECT_EQ(summary.stats.underdetermined, whole.underdetermined_frames);
    EXPECT_EQ(summary.warnings, whole.warnings);
    EXPECT_EQ(summary.doubts, whole.doubts);
  }
}

TEST(Tracker, RunningStatisticsEqualThoseOfTheWholeResult) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  const SynthResult data = SitDown(model, 2e-3);
  const TrackingResult r = Track(model, data.measurements, {});
  const TrackingStats st = StatsOf(r);
  ASSERT_EQ(st.sensors.size(), model.sensors().size());
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    double sum = 0.0, max = 0.0;
    int n = 0;
    for (Eigen::Index f = 0; f < r.position_error_m.rows(); ++f) {
      const double e = r.position_error_m(f, static_cast<Eigen::Index>(s));
      if (e < 0.0) continue;
      sum += e;
      max = std::max(max, e);
      ++n;
    }
    EXPECT_EQ(st.sensors[s].n_pos, n) << model.sensors()[s].name;
    EXPECT_NEAR(st.sensors[s].mean_m, sum / n, 1e-15) << model.sensors()[s].name;
    EXPECT_EQ(st.sensors[s].max_m, max) << model.sensors()[s].name;
    EXPECT_EQ(st.sensors[s].n_rot, 0);
  }
  // 2 mm noise on 15 markers: the mean error sits near the noise, well below 5 mm.
  EXPECT_GT(st.position_error_sum_m / static_cast<double>(st.position_samples), 5e-4);
  EXPECT_LT(st.position_error_sum_m / static_cast<double>(st.position_samples), 5e-3);
  std::vector<double> us;
  for (const FrameResult& f : r.frames) us.push_back(f.solve_us);
  std::sort(us.begin(), us.end());
  EXPECT_NEAR(st.solve_us.Median(), us[us.size() / 2], 0.005 * us[us.size() / 2]);
}

#if !KINEFIT_COUNT_MALLOC
#define SKIP_UNLESS_COUNTING() GTEST_SKIP() << "malloc cannot be counted under AddressSanitizer"
#else
#define SKIP_UNLESS_COUNTING() (void)0
#endif

TEST(TrackerAllocation, StepsAfterTheFirstAllocateNothing) {
  SKIP_UNLESS_COUNTING();
  ASSERT_GT(CountAllocations([] { std::vector<double> v(100); }), 0);  // the counter counts
  const Model model = LoadModel("lower-limb", "v1-markers");
  SynthOptions so;
  so.noise_position_m = 1e-3;
  const SynthResult data = Synthesize(model, SampleBuiltinMotion("sit-down", model, 50.0), so);
  const Measurements m = PrepareMeasurements(model, data.measurements, {}, nullptr, nullptr);
  const std::size_t ns = m.num_sensors();
  ASSERT_EQ(ns, model.sensors().size());
  Tracker tracker;
  tracker.Initialize(model, {});
  tracker.Step({m.time_s[0], std::span<const Sample>(&m.samples[0], ns), false});
  int reinitialised = 0;
  const long allocations = CountAllocations([&] {
    for (std::size_t f = 1; f < m.num_frames(); ++f) {
      reinitialised += tracker.Step({m.time_s[f], std::span<const Sample>(&m.samples[f * ns], ns), false}).reinitialised;
    }
  });
  ASSERT_EQ(reinitialised, 0) << "a re-initialisation may allocate; this trial needs none";
  EXPECT_EQ(allocations, 0);
}

}  // namespace
}  // namespace kinefit
