// Per-sensor weights (σ) and robust-loss choices, from the YAML weights file that
// `kinefit ik --weights` reads, and what weights, robust losses and the temporal prior do
// to the noisy worst case of variant 1 (foot inversion, observed by two markers per foot).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/math/units.h"
#include "kinefit/results/outputs.h"
#include "kinefit/ik/tracking.h"
#include "kinefit/results/weights_file.h"
#include "kinefit/model/model_file.h"
#include "kinefit/synth/synth.h"

namespace kinefit {
namespace {

using ::testing::HasSubstr;

std::filesystem::path WriteWeights(const std::string& name, const std::string& text) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const auto dir = std::filesystem::temp_directory_path() / "kinefit_weights_test" / info->name();
  std::filesystem::create_directories(dir);
  const auto path = dir / name;
  WriteFileAtomic(path, text);
  return path;
}

std::string ErrorOf(const std::string& text, const Model& model) {
  LmOptions o;
  try {
    ApplyWeightsFile(WriteWeights("w.yaml", text), model, o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(WeightsFile, SetsDefaultsPerSensorSigmasAndTheRobustLoss) {
  const Model model = LoadModel("lower-limb", "v2-combined");
  LmOptions o;
  ApplyWeightsFile(WriteWeights("w.yaml",
                                "default: {position_sigma_mm: 2, orientation_sigma_deg: 0.5}\n"
                                "robust: {loss: cauchy, scale_sigmas: 4, sensors: [LFoot, RFoot]}\n"
                                "sensors:\n"
                                "  LFoot: {position_sigma_mm: 5}\n"
                                "  Pelvis: {orientation_sigma_deg: 3}\n"),
                   model, o);
  EXPECT_DOUBLE_EQ(o.default_position_sigma_m, 2e-3);
  EXPECT_DOUBLE_EQ(o.default_orientation_sigma_rad, 0.5 * kRadPerDeg);
  ASSERT_EQ(o.position_sigma_m.size(), model.sensors().size());
  const int lfoot = model.FindSensor("LFoot"), pelvis = model.FindSensor("Pelvis"), rfoot = model.FindSensor("RFoot");
  EXPECT_DOUBLE_EQ(o.position_sigma_m[lfoot], 5e-3);
  EXPECT_DOUBLE_EQ(o.position_sigma_m[pelvis], 2e-3);  // the file's default, not the built-in one
  EXPECT_DOUBLE_EQ(o.orientation_sigma_rad[pelvis], 3.0 * kRadPerDeg);
  EXPECT_DOUBLE_EQ(o.orientation_sigma_rad[lfoot], 0.5 * kRadPerDeg);
  EXPECT_EQ(o.robust_loss, RobustLoss::kCauchy);
  EXPECT_DOUBLE_EQ(o.robust_scale_sigmas, 4.0);
  ASSERT_EQ(o.robust_sensors.size(), model.sensors().size());
  EXPECT_TRUE(o.robust_sensors[lfoot]);
  EXPECT_TRUE(o.robust_sensors[rfoot]);
  EXPECT_FALSE(o.robust_sensors[pelvis]);
}

TEST(WeightsFile, BadFilesNameTheLineAndWhatWasExpected) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  EXPECT_THAT(ErrorOf("sensors:\n  LFot2: {position_sigma_mm: 5}\n", model),
              ::testing::AllOf(HasSubstr("w.yaml:2"), HasSubstr("unknown sensor 'LFot2'"), HasSubstr("LFoot2")));
  EXPECT_THAT(ErrorOf("sensors:\n  LFoot2: {position_sigma_mm: -1}\n", model),
              ::testing::AllOf(HasSubstr(":2"), HasSubstr("position_sigma_mm must be a number from 0.001 to 10000, got '-1'")));
  EXPECT_THAT(ErrorOf("default: {position_sigma_mm: nan}\n", model), HasSubstr("must be a number from 0.001 to 10000"));
  EXPECT_THAT(ErrorOf("defaults: {position_sigma_mm: 1}\n", model),
              ::testing::AllOf(HasSubstr(":1"), HasSubstr("unknown key 'defaults'"), HasSubstr("expected default, robust or sensors")));
  EXPECT_THAT(ErrorOf("robust: {loss: tukey}\n", model), HasSubstr("unknown robust loss 'tukey'"));
  EXPECT_THAT(ErrorOf("default: [1, 2\n", model), HasSubstr("YAML syntax error"));
  EXPECT_THAT(ErrorOf("- 1\n- 2\n", model), HasSubstr("expected a mapping"));
}

// --- The noisy worst case ---------------------------------------------------------------

struct Errors {
  double ankle_inversion_rms_deg = 0.0;  // LAnkle_2, the weakly observed axis
  double mean_rms_deg = 0.0;             // over every joint axis
};

Errors TrackAndCompare(const Model& model, const SynthResult& data, const TrackingOptions& o) {
  const TrackingResult r = Track(model, data.measurements, o);
  EXPECT_EQ(r.failed_frames, 0);
  const AngleErrors e = CompareAngles(model, r, ToMotTable(data.truth, "truth"));
  Errors out;
  for (std::size_t k = 0; k < e.labels.size(); ++k) {
    if (e.labels[k] == "LAnkle_2") out.ankle_inversion_rms_deg = e.rms_deg[k];
    out.mean_rms_deg += e.rms_deg[k] / static_cast<double>(e.labels.size());
  }
  return out;
}

// Variant 1 at 50 Hz with 1 mm noise on every marker, and `foot_extra_m` more on the four
// foot markers (a lab whose foot markers wobble on the shoe).
SynthResult NoisyTrial(const Model& model, double foot_extra_m) {
  SynthOptions s;
  s.noise_position_m = 1e-3;
  SynthResult data = Synthesize(model, SampleBuiltinMotion("sit-down", model, 50.0), s);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  for (const char* name : {"LFoot1", "LFoot2", "RFoot1", "RFoot2"}) {
    const int k = data.measurements.FindSensor(name);
    for (std::size_t f = 0; f < data.measurements.num_frames(); ++f) {
      data.measurements.at(f, k).p_world += foot_extra_m * Vec3(n(rng), n(rng), n(rng));
    }
  }
  return data;
}

TEST(NoisyWorstCase, WhatRobustLossWeightsAndThePriorDoToFootInversion) {
  // Gaussian noise of equal σ: equal weights are the maximum-likelihood choice, a robust
  // loss changes next to nothing (no residual is an outlier), and only information over
  // time — the constant-velocity prior on every frame — lowers the inversion error.
  const Model model = LoadModel("lower-limb", "v1-markers");
  const SynthResult data = NoisyTrial(model, 0.0);
  TrackingOptions robust, foot_heavy, prior;
  robust.lm.robust_loss = RobustLoss::kHuber;
  robust.lm.robust_scale_sigmas = 3.0;
  ApplyWeightsFile(WriteWeights("feet.yaml", "sensors:\n  LFoot1: {position_sigma_mm: 0.3}\n  LFoot2: {position_sigma_mm: 0.3}\n"),
                   model, foot_heavy.lm);
  prior.lm.prior_always = true;
  prior.lm.prior_sigma = 0.5 * kRadPerDeg;
  const Errors e_plain = TrackAndCompare(model, data, {}), e_robust = TrackAndCompare(model, data, robust),
               e_feet = TrackAndCompare(model, data, foot_heavy), e_prior = TrackAndCompare(model, data, prior);
  std::printf("LAnkle_2 RMS: plain %.2f°, huber %.2f°, feet weighted ×11 %.2f°, prior %.2f°\n", e_plain.ankle_inversion_rms_deg,
              e_robust.ankle_inversion_rms_deg, e_feet.ankle_inversion_rms_deg, e_prior.ankle_inversion_rms_deg);
  EXPECT_NEAR(e_robust.ankle_inversion_rms_deg, e_plain.ankle_inversion_rms_deg, 0.1 * e_plain.ankle_inversion_rms_deg);
  // Trusting the foot markers more than they deserve does not help: the error moves from
  // the markers into the posture.
  EXPECT_GT(e_feet.ankle_inversion_rms_deg, 0.9 * e_plain.ankle_inversion_rms_deg);
  EXPECT_GT(e_feet.mean_rms_deg, 0.95 * e_plain.mean_rms_deg);
  EXPECT_LT(e_prior.ankle_inversion_rms_deg, 0.8 * e_plain.ankle_inversion_rms_deg);
}

TEST(NoisyWorstCase, WeightsThatMatchTheNoiseHelp) {
  // When the foot markers really are worse (1 mm + 4 mm), declaring it in the weights file
  // keeps their noise out of the rest of the leg.
  const Model model = LoadModel("lower-limb", "v1-markers");
  const SynthResult data = NoisyTrial(model, 4e-3);
  TrackingOptions matched;
  ApplyWeightsFile(WriteWeights("feet.yaml",
                                "sensors:\n"
                                "  LFoot1: {position_sigma_mm: 4.1}\n  LFoot2: {position_sigma_mm: 4.1}\n"
                                "  RFoot1: {position_sigma_mm: 4.1}\n  RFoot2: {position_sigma_mm: 4.1}\n"),
                   model, matched.lm);
  const Errors e_equal = TrackAndCompare(model, data, {}), e_matched = TrackAndCompare(model, data, matched);
  std::printf("mean joint RMS with noisy feet: equal weights %.2f°, matched weights %.2f°\n", e_equal.mean_rms_deg,
              e_matched.mean_rms_deg);
  EXPECT_LT(e_matched.mean_rms_deg, 0.9 * e_equal.mean_rms_deg);
}

}  // namespace
}  // namespace kinefit
