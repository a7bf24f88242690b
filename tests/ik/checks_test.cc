// ik/checks.h against exact truth: the model's own reference posture as data, scaled and
// turned by known amounts, and tracking results with a known number of capped frames.
#include "kinefit/ik/checks.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/model/model_file.h"
#include "test_util.h"

namespace kinefit {
namespace {

using ::testing::HasSubstr;
using kinefit::testing::ThrowsInputError;

// Three frames of the reference posture's marker positions, each p → scale · R · p + offset.
Measurements ReferenceData(const Model& model, double scale, const Mat3& R) {
  KinematicsData kd(model);
  CalcForwardKinematics(model, State::Reference(model), kd);
  Measurements m;
  for (const Sensor& s : model.sensors()) {
    m.sensor_names.push_back(s.name);
    m.kinds.push_back(s.kind);
  }
  m.time_s = {0.0, 0.02, 0.04};
  for (std::size_t f = 0; f < m.time_s.size(); ++f) {
    for (std::size_t s = 0; s < model.sensors().size(); ++s) {
      Sample x;
      x.p_world = scale * R * SensorPose(model, kd, static_cast<int>(s)).p + Vec3(1.0, 2.0, 0.0);
      m.samples.push_back(x);
    }
  }
  return m;
}

Mat3 AboutX(double angle_rad) { return Eigen::AngleAxisd(angle_rad, Vec3::UnitX()).toRotationMatrix(); }

TEST(Checks, SpreadRatioIsTheScale) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  for (double scale : {1.0, 1e-3, 1e3, 0.7}) {
    EXPECT_NEAR(MarkerSpreadRatio(model, ReferenceData(model, scale, AboutX(0.3))), scale, 1e-9 * scale) << scale;
  }
}

TEST(Checks, UnitsWithinAFactorOfThreePass) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  EXPECT_NO_THROW(CheckUnits(model, ReferenceData(model, 1.0, Mat3::Identity())));
  EXPECT_NO_THROW(CheckUnits(model, ReferenceData(model, 0.4, Mat3::Identity())));  // a small child
  EXPECT_TRUE(ThrowsInputError([&] { CheckUnits(model, ReferenceData(model, 1e-3, Mat3::Identity())); },
                               {"spread 0.001 times", "units look like metres"}));
  EXPECT_TRUE(ThrowsInputError([&] { CheckUnits(model, ReferenceData(model, 1e3, Mat3::Identity())); },
                               {"millimetres read as metres"}));
  EXPECT_TRUE(ThrowsInputError([&] { CheckUnits(model, ReferenceData(model, 1e-2, Mat3::Identity())); },
                               {"metres read as centimetres"}));
}

TEST(Checks, UpDirectionOfTurnedData) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  Vec3 reference_up;
  const Vec3 upright = MeasuredUpDirection(model, ReferenceData(model, 1.0, Mat3::Identity()), &reference_up);
  EXPECT_NEAR(upright.z(), 1.0, 0.02);
  EXPECT_TRUE(upright.isApprox(reference_up, 1e-12));
  // Turned about x, the direction turns with the data.
  const Vec3 turned = MeasuredUpDirection(model, ReferenceData(model, 1.0, AboutX(-M_PI / 2)));
  EXPECT_TRUE(turned.isApprox(AboutX(-M_PI / 2) * upright, 1e-9));
  EXPECT_EQ(CheckUpAxis(model, ReferenceData(model, 1.0, Mat3::Identity())), "");
  EXPECT_EQ(CheckUpAxis(model, ReferenceData(model, 1.0, AboutX(0.6))), "");  // 34°: leaning, not lying
  EXPECT_THAT(CheckUpAxis(model, ReferenceData(model, 1.0, AboutX(-M_PI / 2))), HasSubstr("lies along world +y"));
  EXPECT_THAT(CheckUpAxis(model, ReferenceData(model, 1.0, AboutX(M_PI))), HasSubstr("upside down"));
}

TrackingResult Frames(int capped, int settled, const Model& model, double error_m) {
  TrackingResult r;
  for (int k = 0; k < capped + settled; ++k) {
    FrameResult f;
    f.report.termination = k < capped ? Termination::kMaxIterations : Termination::kConverged;
    r.frames.push_back(f);
  }
  r.position_error_m = Eigen::MatrixXd::Constant(capped + settled, static_cast<Eigen::Index>(model.sensors().size()), error_m);
  r.position_error_m(0, 0) = -1.0;  // no sample: not counted
  return r;
}

TEST(Checks, MostFramesAtTheIterationCapWarn) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  TrackingOptions o;
  EXPECT_TRUE(CheckSolveQuality(model, Frames(5, 5, model, 1e-3), o).empty());  // half: not most
  const auto w = CheckSolveQuality(model, Frames(6, 4, model, 1e-3), o);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_THAT(w[0], HasSubstr("6 of 10 frames stopped at the solver's iteration limit"));
  o.realtime = true;  // the cap is the design there
  EXPECT_TRUE(CheckSolveQuality(model, Frames(10, 0, model, 1e-3), o).empty());
}

TEST(Checks, ErrorsAboveTenSigmaWarn) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  TrackingOptions o;  // σ = 1 mm
  EXPECT_TRUE(CheckSolveQuality(model, Frames(0, 10, model, 9.9e-3), o).empty());
  const auto w = CheckSolveQuality(model, Frames(0, 10, model, 12e-3), o);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_THAT(w[0], HasSubstr("the mean marker error is 12.0 mm, 12 times"));
  o.lm.default_position_sigma_m = 2e-3;
  EXPECT_TRUE(CheckSolveQuality(model, Frames(0, 10, model, 12e-3), o).empty());
}

}  // namespace
}  // namespace kinefit
