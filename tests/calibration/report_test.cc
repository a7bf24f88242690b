// Options, the feedback (table, calibration.json) and the calibrated model's file round trip.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "calib_test_util.h"
#include "kinefit/common/error.h"
#include "kinefit/common/files.h"

namespace kinefit::test {
namespace {

const CalibrationResult& Result() {
  static const CalibrationResult r = [] {
    const Model truth = Subject("v3-clusters");
    SynthOptions so;
    so.noise_position_m = 1e-3;
    const VirtualSession v = Record(truth, ThreeExercises(), so, 25.0);
    CalibrationOptions o;
    o.exercise_names = v.names;
    o.refine_max_frames = 300;
    return Calibrate(Generic("v3-clusters"), v.exercises, o);
  }();
  return r;
}

std::string ErrorOf(const CalibrationOptions& o) {
  try {
    o.Validate();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Options, DefaultsAreValid) { EXPECT_EQ(ErrorOf({}), ""); }

TEST(Options, ValidateNamesTheField) {
  CalibrationOptions o;
  o.reference_duration_s = -1.0;
  EXPECT_EQ(ErrorOf(o), "CalibrationOptions.reference_duration_s must be a positive number of seconds, got -1");
  o = {};
  o.singular_ratio_tolerance = 1.5;
  EXPECT_EQ(ErrorOf(o), "CalibrationOptions.singular_ratio_tolerance must lie in (0, 1), got 1.5");
  o = {};
  o.up_world = Vec3::Zero();
  EXPECT_NE(ErrorOf(o).find("CalibrationOptions.up_world must be a non-zero finite vector"), std::string::npos);
  o = {};
  o.refine_max_frames = 1;
  EXPECT_EQ(ErrorOf(o), "CalibrationOptions.refine_max_frames must be >= 2, got 1");
}

TEST(Options, BadInputsAreInputErrors) {
  const Model generic = Generic("v3-clusters");
  EXPECT_THROW((void)Calibrate(generic, {}), InputError);
  CalibrationOptions o;
  o.reference_exercise = 3;
  Measurements one;
  try {
    (void)Calibrate(generic, {one}, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("reference_exercise is 3 but only 1 exercise(s)"), std::string::npos) << e.what();
  }
  // Data of another sensor set: no sensor matches.
  const Model truth = Subject("v2-combined");
  const VirtualSession v = Record(truth, std::vector<std::string>{"calib-hips"}, {}, 10.0);
  try {
    (void)Calibrate(generic, v.exercises);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("none of the exercises holds a sensor of model 'lower-limb'"), std::string::npos) << e.what();
  }
  // Same names, other kinds: the data say orientation, the model combined (the other way
  // round is fine: a combined sensor serves an orientation sensor, as in tracking).
  const VirtualSession imu = Record(Subject("v2-orientation"), std::vector<std::string>{"calib-hips"}, {}, 10.0);
  try {
    (void)Calibrate(Generic("v2-combined"), imu.exercises);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is a orientation sensor in the data but a combined sensor in the model; load the model "
                                         "with the sensor set the data were recorded with"),
              std::string::npos)
        << e.what();
  }
}

TEST(Report, JsonCarriesEveryJointsFeedback) {
  const CalibrationResult& r = Result();
  const nlohmann::json j = nlohmann::json::parse(FormatCalibrationJson(r));
  EXPECT_EQ(j["kinefit_calibration"], 1);
  EXPECT_EQ(j["generic_model"], "lower-limb");
  ASSERT_EQ(j["joints"].size(), 6u);
  for (std::size_t k = 0; k < 6; ++k) {
    const auto& x = j["joints"][k];
    EXPECT_EQ(x["name"], r.joints[k].name);
    EXPECT_EQ(x["verdict"], "ok");
    EXPECT_EQ(x["centre_parent_m"].size(), 3u);
    EXPECT_EQ(x["centre_child_m"].size(), 3u);
    EXPECT_DOUBLE_EQ(x["centre_parent_m"][2].get<double>(), r.joints[k].c_parent.z());
    EXPECT_EQ(x["singular_values"].size(), 6u);
    EXPECT_GT(x["delta_max_m"].get<double>(), 0.0);
    EXPECT_GT(x["rms_m"].get<double>(), 0.0);
    EXPECT_EQ(x["frames_used"], r.joints[k].frames_used);
    EXPECT_EQ(x["frames_used_per_exercise"].size(), 3u);
    EXPECT_EQ(x["range_of_motion_deg"].size(), 3u);
    // Every located joint reports its main rotation axis (a unit vector).
    ASSERT_FALSE(x["axis"].is_null());
    const auto& d = x["axis"]["direction_parent"];
    EXPECT_NEAR(Vec3(d[0].get<double>(), d[1].get<double>(), d[2].get<double>()).norm(), 1.0, 1e-12);
    EXPECT_TRUE(x["trusted"].get<bool>());
    EXPECT_GT(x["centre_uncertainty_m"].get<double>(), 0.0);
  }
  EXPECT_EQ(j["exercises"].size(), 3u);
  EXPECT_EQ(j["exercises"][1]["name"], "calib-knees");
  EXPECT_EQ(j["exercises"][1]["frames_used_per_joint"]["LKnee"], r.joints[1].frames_used_per_exercise[1]);
  EXPECT_EQ(j["segments"].size(), 7u);
  EXPECT_EQ(j["sensors"].size(), 21u);
  EXPECT_TRUE(j["refinement"]["ran"].get<bool>());
  EXPECT_TRUE(j["refinement"]["converged"].get<bool>());
  EXPECT_TRUE(j["trustworthy"].get<bool>());
  EXPECT_TRUE(j["problems"].empty());
}

TEST(Report, TableShowsJointsVerdictsAndRefinement) {
  const std::string t = FormatCalibrationTable(Result());
  // The quantities are named in words, not by the thesis's symbols alone.
  for (const char* s : {"LHip", "RKnee", "LAnkle", " ok ", "segments:", "LThigh", "exercises:", "calib-ankles", "refinement:",
                        "informative", "largest", "centre gap", "RMS", "range of motion", "main rotation axis", "converged"}) {
    EXPECT_NE(t.find(s), std::string::npos) << s << " in:\n" << t;
  }
}

TEST(Report, WriteCalibrationJsonWritesTheFile) {
  const auto path = std::filesystem::temp_directory_path() / "kinefit_calibration_test" / "calibration.json";
  WriteCalibrationJson(path, Result());
  EXPECT_EQ(ReadFile(path), FormatCalibrationJson(Result()));
  std::filesystem::remove_all(path.parent_path());
}

TEST(Report, CalibratedModelRoundTripsThroughItsFile) {
  const Model& m = Result().model;
  const auto path = std::filesystem::temp_directory_path() / "kinefit_calibration_roundtrip.yaml";
  WriteFileAtomic(path, ModelToYaml(m, "calibrated by the calibration tests"));
  const Model back = LoadModel(path.string());
  std::filesystem::remove(path);
  const ModelErrors e = Compare(back, m);
  EXPECT_LT(e.joint_position_m, 1e-15);
  EXPECT_LT(e.joint_rotation_deg, 1e-9);
  EXPECT_LT(e.length_m, 1e-15);
  EXPECT_LT(e.sensor_position_m, 1e-15);
  ASSERT_EQ(back.sensors().size(), m.sensors().size());
  for (std::size_t s = 0; s < m.sensors().size(); ++s) EXPECT_EQ(back.sensors()[s].name, m.sensors()[s].name);
}

}  // namespace
}  // namespace kinefit::test
