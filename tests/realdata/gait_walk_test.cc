// OpenSim's gait2354 subject: the lower-limb model calibrated from the subject's own
// static trial and walk, then IK on the walk, compared with OpenSim's IK result.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "kinefit/calibration/calibration.h"
#include "kinefit/common/text.h"
#include "kinefit/results/outputs.h"
#include "realdata_util.h"

namespace kinefit {
namespace {

using testing::SharedData;

constexpr const char* kStatic = "gait/opensim-gait2354/subject01_static.trc";
constexpr const char* kWalk = "gait/opensim-gait2354/subject01_walk1.trc";
constexpr const char* kOpenSimIk = "gait/opensim-gait2354/subject01_walk1_ik.mot";

// Calibrated once for all tests of this file.
struct Subject01 {
  Model model;
  CalibrationResult calibration;
  Measurements walk;
};

const Subject01& Calibrated() {
  static const Subject01 s = [] {
    const SensorMap map = LoadSensorMap("gait2354");
    const Measurements stat = testing::Mapped(kStatic, map);
    Subject01 out;
    out.walk = testing::Mapped(kWalk, map);
    CalibrationOptions o;
    o.exercise_names = {"subject01_static.trc", "subject01_walk1.trc"};
    // A walk turns knees and ankles about one axis (flexion) and the hips mostly so, too
    // little for functional centres: knee and ankle centres come from the static trial's
    // epicondyle and malleolus markers, the hips from Harrington's regression on the
    // pelvic markers (a gait lab's default; the walk's hip motion, taken as hinge-like,
    // gave thighs 0.475 / 0.455 m).
    o.landmark_centres = {{"LKnee", {"L.Knee.Lat", "L.Knee.Med"}},
                          {"RKnee", {"R.Knee.Lat", "R.Knee.Med"}},
                          {"LAnkle", {"L.Ankle.Lat", "L.Ankle.Med"}},
                          {"RAnkle", {"R.Ankle.Lat", "R.Ankle.Med"}}};
    for (const char* hip : {"LHip", "RHip"}) {
      o.regression_centres.push_back({hip, HipRegression::kHarrington2007, "L.ASIS", "R.ASIS", {"V.Sacral"}, 0.0, 0.007});
    }
    o.refine_max_frames = 200;
    out.calibration = Calibrate(testing::LowerLimbWithMap(map, stat), {stat, out.walk}, o);
    out.model = out.calibration.model;
    return out;
  }();
  return s;
}

double Length(const Model& m, const char* segment) { return m.segments()[static_cast<std::size_t>(m.FindSegment(segment))].length_m; }

TEST(RealGait2354, CalibratedFromTheStaticTrialAndTheWalk) {
  KINEFIT_REQUIRE_SHARED(SharedData(kWalk));
  const Subject01& s = Calibrated();
  SCOPED_TRACE(FormatCalibrationTable(s.calibration));
  const Model& m = s.model;
  for (const JointCalibration& c : s.calibration.joints) {
    // Hips by regression, knees and ankles from the static trial's landmarks (see Calibrated()).
    const bool hip = c.name.find("Hip") != std::string::npos;
    EXPECT_EQ(c.verdict, hip ? JointVerdict::kFromRegression : JointVerdict::kFromLandmarks) << c.name << ": " << c.message;
    // The walk's motion agrees with every centre about as well as real skin markers allow
    // (thesis: δmax ≈ 2–4 cm): 19–29 mm here.
    EXPECT_LT(c.delta_max_m, 0.035) << c.name;
    EXPECT_GT(c.frames_used, 60) << c.name;
    // The refinement keeps landmark and regression centres where they were put (it moved
    // landmark centres 18–144 mm before issue 13).
    EXPECT_LT(c.refinement_shift_m, 1e-4) << c.name;
  }
  // OpenSim's scaled model of this subject (MANIFEST): femur 0.45 m, tibia 0.43 m, hip
  // centres 0.17 m apart. Measured: thighs 0.457 / 0.453 m, shanks 0.425 / 0.443 m, hips
  // 0.187 m apart.
  for (const char* thigh : {"LThigh", "RThigh"}) EXPECT_NEAR(Length(m, thigh), 0.45, 0.015) << thigh;
  for (const char* shank : {"LLowerLeg", "RLowerLeg"}) EXPECT_NEAR(Length(m, shank), 0.43, 0.025) << shank;
  EXPECT_NEAR(Length(m, "LThigh"), Length(m, "RThigh"), 0.01);
  EXPECT_NEAR(Length(m, "Pelvis"), 0.17, 0.025);
  EXPECT_TRUE(s.calibration.problems.empty());
  EXPECT_NEAR(Length(m, "LLowerLeg"), Length(m, "RLowerLeg"), 0.02);
  EXPECT_GT(Length(m, "Pelvis"), 0.12);
  EXPECT_LT(Length(m, "Pelvis"), 0.22);
}

TEST(RealGait2354, BadLandmarkCentresAreClearErrors) {
  KINEFIT_REQUIRE_SHARED(SharedData(kWalk));
  const SensorMap map = LoadSensorMap("gait2354");
  const Measurements stat = testing::Mapped(kStatic, map), walk = testing::Mapped(kWalk, map);
  const Model model = testing::LowerLimbWithMap(map, stat);
  const auto calibrate = [&](std::vector<LandmarkCentre> landmarks, int reference) {
    CalibrationOptions o;
    o.reference_exercise = reference;
    o.exercise_names = {"subject01_static.trc", "subject01_walk1.trc"};
    o.refine = false;
    o.landmark_centres = std::move(landmarks);
    Calibrate(model, {stat, walk}, o);
  };
  EXPECT_TRUE(testing::ThrowsInputError([&] { calibrate({{"LKnees", {"L.Knee.Lat"}}}, 0); },
                                        {"landmark centre: unknown joint 'LKnees'", "did you mean LKnee"}));
  EXPECT_TRUE(testing::ThrowsInputError([&] { calibrate({{"LKnee", {"L.Knee.Side"}}}, 0); },
                                        {"landmark centre of LKnee: 'L.Knee.Side' is not a position sensor (marker)"}));
  EXPECT_TRUE(testing::ThrowsInputError([&] { calibrate({{"LKnee", {}}}, 0); }, {"landmark centre of LKnee: no landmark sensors given"}));
  // The walk has no epicondyle markers: as the reference posture it cannot place them.
  EXPECT_TRUE(testing::ThrowsInputError([&] { calibrate({{"LKnee", {"L.Knee.Lat", "L.Knee.Med"}}}, 1); },
                                        {"marker L.Knee.Lat has no valid sample in the reference posture", "subject01_walk1"}));
}

TEST(RealGait2354, WalkTracksTheMarkersAndMatchesOpenSimsFlexionCurves) {
  KINEFIT_REQUIRE_SHARED(SharedData(kWalk));
  const Subject01& s = Calibrated();
  const TrackingResult r = Track(s.model, s.walk, {});
  testing::MaybeWriteOutputs("gait2354-walk", s.model, r);
  EXPECT_EQ(r.failed_frames, 0);
  EXPECT_EQ(r.reinitialised_frames, 0);
  // Per frame over all 151 frames (27 markers): RMS 4.3 mm on average, 7.9 mm at worst;
  // the largest single marker error 31 mm. OpenSim's
  // guidance: RMS < 1–2 cm, max < 2–4 cm. (The first approximation without calibration,
  // docs/real-data.md: 10.4 mm mean RMS.)
  const testing::FrameErrors e = testing::PositionErrors(r);
  ASSERT_EQ(e.rms_m.size(), 151u);
  EXPECT_LT(e.MeanRms(), 0.005);
  EXPECT_LT(e.WorstRms(), 0.009);
  EXPECT_LT(e.WorstMax(), 0.035);
  EXPECT_LT(e.MeanMax(), 0.012);

  // OpenSim's IK covers 0.4–1.6 s (73 frames at 60 Hz, the walk's own frames).
  const io::NumericTable opensim = io::ReadSto(SharedData(kOpenSimIk));
  std::vector<double> times;
  std::vector<std::size_t> frames;
  for (std::size_t f = 0; f < r.time_s.size(); ++f) {
    if (r.time_s[f] >= opensim.time_s.front() - 1e-6 && r.time_s[f] <= opensim.time_s.back() + 1e-6) {
      times.push_back(r.time_s[f]);
      frames.push_back(f);
    }
  }
  ASSERT_EQ(times.size(), 73u);
  // Both models: hip flexion +, knee flexion − (kinefit's Bryant 1-angle, notation.md;
  // OpenSim's hip_flexion and knee_angle), so no sign change; the offsets differ (other
  // joint frames: kinefit's are upright in the static trial), so the means are removed.
  struct Expected {
    const char* joint;
    const char* opensim;
    double min_pearson, max_rms_deg;
  };
  // Measured: knees r 0.991 / 0.986, RMS 3.3° / 4.1°; hips r 0.995 / 0.994, 2.2° / 2.0°.
  // kinefit's knee is a ball joint (OpenSim's a one-axis joint), so part of its flexion
  // can go into the other axes.
  for (const Expected& x : {Expected{"RKnee", "knee_angle_r", 0.98, 5.0}, Expected{"LKnee", "knee_angle_l", 0.98, 5.0},
                            Expected{"RHip", "hip_flexion_r", 0.99, 3.0}, Expected{"LHip", "hip_flexion_l", 0.99, 3.0}}) {
    const std::vector<double> all = testing::JointAngleDeg(s.model, r, x.joint, 0);
    std::vector<double> mine;
    for (std::size_t f : frames) mine.push_back(all[f]);
    const testing::CurveComparison c = testing::CompareCurves(mine, testing::ColumnAt(opensim, x.opensim, times));
    SCOPED_TRACE(fmt::format("{} vs {}: r {:.4f}, RMS {:.2f}°, range {:.1f}° vs {:.1f}°", x.joint, x.opensim, c.pearson, c.rms_deg,
                             c.range_a_deg, c.range_b_deg));
    EXPECT_GT(c.pearson, x.min_pearson);
    EXPECT_LT(c.rms_deg, x.max_rms_deg);
    // Ranges (knees ≈ 70°, hips ≈ 43°) within 5°; kinefit's hips 39–42°.
    EXPECT_NEAR(c.range_a_deg, c.range_b_deg, 5.0);
  }
}

// Issue 14: the clinical angles (anatomical frames from the static trial's landmarks,
// joint coordinate system) against OpenSim's coordinates of the same names, offsets kept.
TEST(RealGait2354, ClinicalAnglesAgainstOpenSims) {
  KINEFIT_REQUIRE_SHARED(SharedData(kWalk));
  const Subject01& s = Calibrated();
  // Pelvis from the ASIS and the sacrum, thighs from the hip centres and epicondyles,
  // shanks from the knee centres and malleoli.
  EXPECT_EQ(s.calibration.anatomical_frames.size(), 5u) << Join(s.calibration.anatomical_frames, "; ");
  const TrackingResult r = Track(s.model, s.walk, {});
  const io::NumericTable mine = AngleTable(s.model, r, AngleConvention::kClinical);
  const io::NumericTable opensim = io::ReadSto(SharedData(kOpenSimIk));
  std::vector<double> times;
  std::vector<Eigen::Index> frames;
  for (std::size_t f = 0; f < r.time_s.size(); ++f) {
    if (r.time_s[f] >= opensim.time_s.front() - 1e-6 && r.time_s[f] <= opensim.time_s.back() + 1e-6) {
      times.push_back(r.time_s[f]);
      frames.push_back(static_cast<Eigen::Index>(f));
    }
  }
  ASSERT_EQ(times.size(), 73u);
  // Measured (r, offset = mean kinefit − mean OpenSim): flexion 0.995 / 0.994, +0.5° /
  // −0.5°; knees 0.996 / 0.991, −6.1° / −5.8°; pelvis rotation 0.997, −1.2°. Issue 14's
  // target for hip adduction and rotation (r ≥ 0.9, offsets < 5°) is NOT reached:
  // adduction r 0.33 / 0.44 (+4.4° / −2.3°), rotation 0.56 / −0.50 (−1.8° / −12.4°), with
  // the Bryant axes of upright frames 0.16 / −0.61 and 0.56 / −0.06 (docs/real-data.md).
  // The bounds below hold what is reached so that a regression shows.
  struct Expected {
    const char* label;
    double sign;  // OpenSim's gait2354 knee_angle is negative in flexion
    double min_pearson, max_offset_deg;
    const char* opensim = nullptr;  // OpenSim's name when it differs
  };
  for (const Expected& x : {Expected{"hip_flexion_r", 1, 0.99, 2}, Expected{"hip_flexion_l", 1, 0.99, 2},
                            Expected{"knee_angle_r", -1, 0.99, 7}, Expected{"knee_angle_l", -1, 0.986, 7},
                            Expected{"pelvis_rotation", 1, 0.99, 2},
                            Expected{"hip_adduction_r", 1, 0.25, 5}, Expected{"hip_adduction_l", 1, 0.35, 3},
                            Expected{"hip_rotation_r", 1, 0.45, 3}, Expected{"hip_rotation_l", 1, -1, 14}}) {  // its r: reported only
    std::vector<double> a, b = testing::ColumnAt(opensim, x.opensim ? x.opensim : x.label, times);
    for (const Eigen::Index f : frames) a.push_back(mine.values(f, mine.Column(x.label)));
    for (double& v : b) v *= x.sign;
    const testing::CurveComparison c = testing::CompareCurves(a, b);
    fmt::print("{:<16} r {:.3f}  offset {:+.1f} deg  RMS (means removed) {:.1f} deg  range {:.1f} / {:.1f} deg\n", x.label, c.pearson,
               c.offset_deg, c.rms_deg, c.range_a_deg, c.range_b_deg);
    EXPECT_GE(c.pearson, x.min_pearson) << x.label;
    EXPECT_LT(std::abs(c.offset_deg), x.max_offset_deg) << x.label;
  }
}

}  // namespace
}  // namespace kinefit
