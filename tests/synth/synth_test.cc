#include "kinefit/synth/synth.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "kinefit/common/error.h"
#include "kinefit/io/sto.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"
#include "kinefit/model/model_file.h"

namespace kinefit {
namespace {

using ::testing::HasSubstr;

std::filesystem::path TempDir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("kinefit_synth_" + name);
  std::filesystem::remove_all(d);
  return d;
}

// The acceptance test of issue 2: 15 sensors at 50 Hz whose positions agree with forward
// kinematics of truth.mot to 1e-12 m, read back from the files written.
TEST(Synth, WrittenPositionsMatchForwardKinematicsOfTruth) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  const SynthResult r = Synthesize(model, SampleBuiltinMotion("sit-down", model, 50.0), {});
  const auto dir = TempDir("fk");
  WriteSynthOutputs(dir, model, r);
  const Measurements m = ReadMeasurements(dir);
  ASSERT_EQ(m.num_sensors(), 15u);
  EXPECT_NEAR(m.rate_hz(), 50.0, 1e-9);
  EXPECT_EQ(m.num_frames(), 301u);
  const MotionCurves truth = ReadMotion(dir / "truth.mot", model);
  ASSERT_EQ(truth.time_s.size(), m.num_frames());
  KinematicsData data(model);
  double worst = 0.0;
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    EXPECT_NEAR(truth.time_s[f], m.time_s[f], 1e-12);
    CalcForwardKinematics(model, StateFromCurves(model, truth, f), data);
    for (std::size_t s = 0; s < m.num_sensors(); ++s) {
      const int ms = model.FindSensor(m.sensor_names[s]);
      worst = std::max(worst, (SensorPose(model, data, ms).p - m.at(f, s).p_world).norm());
    }
  }
  // truth.mot carries 12 significant digits of degrees: ~1e-12 rad → ~1e-12 m at 1 m.
  EXPECT_LT(worst, 1e-11);
  // And the in-memory truth (no file rounding) agrees to 1e-12 m.
  double worst_mem = 0.0;
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    CalcForwardKinematics(model, StateFromCurves(model, r.truth, f), data);
    for (std::size_t s = 0; s < m.num_sensors(); ++s) {
      worst_mem = std::max(worst_mem, (SensorPose(model, data, static_cast<int>(s)).p - m.at(f, s).p_world).norm());
    }
  }
  EXPECT_LT(worst_mem, 1e-12);
  EXPECT_TRUE(std::filesystem::exists(dir / "markers.trc"));
  EXPECT_TRUE(std::filesystem::exists(dir / "joint_centres.csv"));
}

TEST(Synth, SitDownHasTheDescribedRanges) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  const MotionCurves c = SampleBuiltinMotion("sit-down", model, 50.0);
  const auto col = [&](const std::string& label) {
    const auto it = std::find(c.labels.begin(), c.labels.end(), label);
    return c.values.col(it - c.labels.begin());
  };
  const double deg = kDegPerRad;
  EXPECT_NEAR(col("Pelvis_tz")(0) - col("Pelvis_tz")(300), 0.40, 1e-9);
  EXPECT_LT(col("Pelvis_ty")(300), -0.1);  // moves back
  EXPECT_NEAR(col("LHip_1").maxCoeff() * deg, 90.0, 8.0);
  EXPECT_NEAR(-col("LKnee_1").minCoeff() * deg, 90.0, 10.0);
  EXPECT_NEAR(col("LAnkle_1")(300) * deg, 15.0, 1.0);
  EXPECT_GT(col("LHip_2").cwiseAbs().maxCoeff() * deg, 2.0);  // not planar
  EXPECT_GT(col("LHip_3").cwiseAbs().maxCoeff() * deg, 2.0);
}

TEST(Synth, NoiseHasTheRequestedSigmaAndIsDeterministic) {
  const Model model = LoadModel("lower-limb", "v2-combined");
  const MotionCurves motion = SampleBuiltinMotion("sit-down", model, 50.0);
  SynthOptions o;
  o.noise_position_m = 1e-3;
  o.noise_orientation_rad = 0.5 * kRadPerDeg;
  o.seed = 42;
  const SynthResult exact = Synthesize(model, motion, {});
  const SynthResult a = Synthesize(model, motion, o);
  const SynthResult b = Synthesize(model, motion, o);
  double sp = 0.0, sr = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.measurements.samples.size(); ++i) {
    const Sample& x = a.measurements.samples[i];
    const Sample& e = exact.measurements.samples[i];
    EXPECT_EQ(x.p_world, b.measurements.samples[i].p_world);
    sp += (x.p_world - e.p_world).squaredNorm();
    sr += LogSO3(e.R_world.transpose() * x.R_world).squaredNorm();
    ++n;
  }
  // 3·n draws per quantity: the sample σ is within a few percent of the requested σ.
  EXPECT_NEAR(std::sqrt(sp / (3.0 * n)), 1e-3, 0.05e-3);
  EXPECT_NEAR(std::sqrt(sr / (3.0 * n)), 0.5 * kRadPerDeg, 0.05 * 0.5 * kRadPerDeg);
  o.seed = 43;
  EXPECT_NE(Synthesize(model, motion, o).measurements.samples[0].p_world, a.measurements.samples[0].p_world);
}

TEST(Synth, DropoutsMisplacementAndMissingSensors) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  const MotionCurves motion = SampleBuiltinMotion("sit-down", model, 50.0);
  SynthOptions o;
  o.dropouts.push_back({"LThigh1", 3.0, 3.5});
  o.misplacements.push_back({"LFoot2", Vec3(0.03, 0, 0), Vec3::Zero()});
  o.without = {"RFoot1"};
  const SynthResult r = Synthesize(model, motion, o);
  const Measurements& m = r.measurements;
  EXPECT_EQ(m.num_sensors(), 14u);
  EXPECT_EQ(m.FindSensor("RFoot1"), -1);
  const int t1 = m.FindSensor("LThigh1");
  int dropped = 0;
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    const bool in_gap = m.time_s[f] >= 3.0 - 1e-9 && m.time_s[f] <= 3.5 + 1e-9;
    EXPECT_EQ(m.at(f, t1).quality, in_gap ? 0.0 : 1.0) << m.time_s[f];
    dropped += !m.at(f, t1).valid();
  }
  EXPECT_EQ(dropped, 26);  // 3.00, 3.02, ..., 3.50
  // The misplaced marker sits 3 cm along the foot's 1-axis from where the model puts it.
  KinematicsData d(model);
  const int f2 = m.FindSensor("LFoot2");
  for (std::size_t f : {0u, 150u, 300u}) {
    CalcForwardKinematics(model, StateFromCurves(model, r.truth, f), d);
    const Pose X_foot = d.X_world_segment[model.FindSegment("LFoot")];
    const Vec3 model_p = SensorPose(model, d, model.FindSensor("LFoot2")).p;
    EXPECT_LT((m.at(f, f2).p_world - model_p - X_foot.R * Vec3(0.03, 0, 0)).norm(), 1e-12);
  }
}

TEST(Synth, UnknownSensorNamesGiveCloseMatches) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  const MotionCurves motion = SampleBuiltinMotion("sit-down", model, 10.0);
  SynthOptions o;
  o.without = {"LFot2"};
  try {
    Synthesize(model, motion, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("--without: unknown sensor 'LFot2'; did you mean LFoot2"));
  }
  EXPECT_THROW(SampleBuiltinMotion("sit-up", model, 50.0), InputError);
  EXPECT_THROW(SampleBuiltinMotion("sit-down", model, -5.0), InputError);
}

TEST(Synth, CalibrationExercisesStartInTheReferencePosture) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  for (const std::string name : {"calib-hips", "calib-knees", "calib-ankles", "calib-all"}) {
    const MotionCurves c = SampleBuiltinMotion(name, model, 50.0);
    // First second: all joint angles zero.
    for (std::size_t f = 0; f < 50; ++f) EXPECT_LT(c.values.row(static_cast<Eigen::Index>(f)).tail(18).norm(), 1e-15) << name;
    EXPECT_GT(c.values.rightCols(18).cwiseAbs().maxCoeff() * kDegPerRad, 15.0) << name;
  }
}

}  // namespace
}  // namespace kinefit
