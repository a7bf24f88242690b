// Gait events (motion/gait_events.h): Zeni's detection on heel and toe tracks whose
// extrema are known by construction (overground and treadmill, any lab axes, noise),
// cycles from events, and the foot points of a tracked model.
#include "kinefit/motion/gait_events.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/model/model_file.h"
#include "kinefit/synth/motion.h"

namespace kinefit {
namespace {

constexpr double kRate = 100.0, kStride = 1.0, kDuration = 5.0, kFrame = 1.0 / kRate;

// Heel and toe relative to the pelvis along the walking direction: the heel farthest
// forward at its strike, the toe farthest back at its foot off (60 % of the cycle); a
// second harmonic keeps the curve from being a plain sinusoid without moving the extrema.
double HeelForward(double t, double strike) {
  const double w = 2.0 * M_PI * (t - strike) / kStride;
  return 0.30 * std::cos(w) + 0.04 * std::cos(2.0 * w);
}
double ToeForward(double t, double foot_off) {
  const double w = 2.0 * M_PI * (t - foot_off) / kStride;
  return 0.15 - 0.28 * std::cos(w) - 0.03 * std::cos(2.0 * w);
}

// Right strikes at 0.5 + k, left at k (k = 0..5): the left ones at the trial's ends are
// not whole swings. Up is the lab's +y, the walk heads 30° off its x axis.
GaitTracks Walk(bool overground, double noise_m) {
  const Vec3 up = Vec3::UnitY(), forward(std::cos(M_PI / 6), 0.0, std::sin(M_PI / 6)), right = forward.cross(up);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, noise_m);
  auto jitter = [&] { return Vec3(noise(rng), noise(rng), noise(rng)); };
  GaitTracks t;
  for (int f = 0; f <= static_cast<int>(kDuration * kRate); ++f) {
    const double time = f * kFrame;
    const Vec3 pelvis = 0.95 * up + (overground ? 1.3 * time : 0.0) * forward + 0.01 * std::sin(2 * M_PI * time) * right;
    t.time_s.push_back(time);
    t.pelvis.push_back(pelvis);
    for (int side = 0; side < 2; ++side) {
      const double strike = side == 0 ? 0.0 : 0.5;
      const Vec3 lateral = (side == 0 ? -0.09 : 0.09) * right;
      t.heel[side].push_back(pelvis + lateral - 0.88 * up + HeelForward(time, strike) * forward + jitter());
      t.toe[side].push_back(pelvis + lateral - 0.90 * up + ToeForward(time, strike + 0.6 * kStride) * forward + jitter());
    }
  }
  return t;
}

std::vector<double> Times(const std::vector<TrialEvent>& events, const std::string& context, const std::string& label) {
  std::vector<double> out;
  for (const TrialEvent& e : events) {
    if (e.context == context && e.label == label) out.push_back(e.time_s);
  }
  return out;
}

void ExpectTimes(const std::vector<double>& got, const std::vector<double>& want, double tolerance, const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (std::size_t k = 0; k < want.size(); ++k) EXPECT_NEAR(got[k], want[k], tolerance) << what << " #" << k;
}

TEST(GaitEvents, ZeniFindsEveryWholeSwingWithinOneFrame) {
  for (const bool overground : {false, true}) {
    for (const double noise : {0.0, 0.5e-3}) {
      const std::string what = std::string(overground ? "overground" : "treadmill") + (noise > 0 ? ", 0.5 mm noise" : "");
      std::vector<std::string> warnings;
      const auto events = DetectGaitEvents(Walk(overground, noise), &warnings);
      EXPECT_TRUE(warnings.empty()) << what;
      // Exact extrema sampled at 100 Hz: the parabola puts them well within a frame;
      // with noise, within one frame.
      const double tol = noise > 0 ? kFrame : 0.1 * kFrame;
      ExpectTimes(Times(events, "Right", "Foot Strike"), {0.5, 1.5, 2.5, 3.5, 4.5}, tol, what + ": right strikes");
      ExpectTimes(Times(events, "Left", "Foot Strike"), {1.0, 2.0, 3.0, 4.0}, tol, what + ": left strikes");
      ExpectTimes(Times(events, "Right", "Foot Off"), {1.1, 2.1, 3.1, 4.1}, tol, what + ": right foot offs");
      ExpectTimes(Times(events, "Left", "Foot Off"), {0.6, 1.6, 2.6, 3.6, 4.6}, tol, what + ": left foot offs");
    }
  }
}

TEST(GaitEvents, StandingStillAndMissingFeetGiveNoEvents) {
  GaitTracks t = Walk(false, 0.0);
  for (int side = 0; side < 2; ++side) {
    for (std::size_t f = 0; f < t.time_s.size(); ++f) {
      t.heel[side][f] = t.heel[side][0];
      t.toe[side][f] = t.toe[side][0];
    }
  }
  for (auto& p : t.pelvis) p = t.pelvis[0];
  EXPECT_TRUE(DetectGaitEvents(t).empty());

  GaitTracks gap = Walk(false, 0.0);
  for (std::size_t f = 140; f < 160; ++f) gap.heel[1][f] = Vec3::Constant(NAN);  // across the strike at 1.5 s
  const auto events = DetectGaitEvents(gap);
  const auto right = Times(events, "Right", "Foot Strike");
  EXPECT_EQ(right.size(), 4u) << "a strike inside a gap is not guessed";
  for (double s : right) EXPECT_GT(std::abs(s - 1.5), 0.4);

  GaitTracks none = Walk(false, 0.0);
  for (auto* side : {&none.heel[0], &none.heel[1]}) *side = none.pelvis;  // heels at the pelvis
  std::vector<std::string> warnings;
  EXPECT_TRUE(DetectGaitEvents(none, &warnings).empty());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("not below the pelvis"), std::string::npos) << warnings[0];
}

TEST(GaitEvents, CyclesRunFromStrikeToStrikeWithTheirFootOff) {
  const std::vector<TrialEvent> events{{"Left", "Foot Strike", 0.20}, {"left", "Foot Off", 0.85}, {"LEFT", "Foot Strike", 1.30},
                                       {"Right", "Foot Strike", 0.75}, {"Left", "Foot Off", 1.95},  {"Left", "Foot Strike", 2.40},
                                       {"Right", "Heel Strike", 1.85}, {"Left", "Foot Strike", 3.60}, {"General", "Foot Strike", 1.0}};
  const auto left = GaitCyclesFromEvents(events, GaitSide::kLeft, 0.0, 3.0);
  ASSERT_EQ(left.size(), 2u) << "the stride ending at 3.6 s lies past the trial's end";
  EXPECT_DOUBLE_EQ(left[0].strike_s, 0.20);
  EXPECT_DOUBLE_EQ(left[0].foot_off_s, 0.85);
  EXPECT_DOUBLE_EQ(left[0].next_strike_s, 1.30);
  EXPECT_DOUBLE_EQ(left[1].foot_off_s, 1.95);
  EXPECT_NEAR(left[1].stride_s(), 1.10, 1e-12);
  const auto right = GaitCyclesFromEvents(events, GaitSide::kRight, 0.0, 3.0);
  ASSERT_EQ(right.size(), 1u);
  EXPECT_DOUBLE_EQ(right[0].next_strike_s, 1.85);
  EXPECT_TRUE(std::isnan(right[0].foot_off_s)) << "no right foot off between its strikes";
}

// The lower-limb model walking (synth's built-in `walk`): heel and toe are the foot's
// rear and front markers, and every stride of its exact kinematics lasts 1.1 s.
TEST(GaitEvents, TracksFromAWalkingModel) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  const MotionCurves walk = SampleBuiltinMotion("walk", model, 100.0);
  std::vector<std::vector<Pose>> X;
  KinematicsData kd(model);
  for (std::size_t f = 0; f < walk.time_s.size(); ++f) {
    CalcForwardKinematics(model, StateFromCurves(model, walk, f), kd);
    X.push_back(kd.X_world_segment);
  }
  GaitTracks tracks;
  std::string why;
  ASSERT_TRUE(GaitTracksFromModel(model, walk.time_s, X, &tracks, &why)) << why;
  const int lfoot = model.FindSegment("LFoot");
  const auto& heel_marker = model.sensors()[static_cast<std::size_t>(model.FindSensor("LFoot1"))];
  EXPECT_LT((tracks.heel[0][0] - X[0][static_cast<std::size_t>(lfoot)] * heel_marker.X_segment_sensor.p).norm(), 1e-12)
      << "LFoot1 (heel) is the left foot's rear point";
  const auto events = DetectGaitEvents(tracks);
  for (const auto side : {GaitSide::kLeft, GaitSide::kRight}) {
    const auto cycles = GaitCyclesFromEvents(events, side, walk.time_s.front(), walk.time_s.back());
    ASSERT_GE(cycles.size(), 4u) << ToString(side);
    for (const GaitCycle& c : cycles) {
      EXPECT_NEAR(c.stride_s(), 1.1, 1e-3) << ToString(side);
      ASSERT_TRUE(std::isfinite(c.foot_off_s)) << ToString(side);
      const double stance = (c.foot_off_s - c.strike_s) / c.stride_s();
      EXPECT_GT(stance, 0.5) << ToString(side);
      EXPECT_LT(stance, 0.75) << ToString(side);
    }
  }
}

}  // namespace
}  // namespace kinefit
