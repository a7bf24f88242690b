#include "kinefit/model/model_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "kinefit/common/error.h"

namespace kinefit {
namespace {

using ::testing::HasSubstr;

TEST(BuiltinModel, LowerLimbHasThesisStructure) {
  const Model m = LoadModel("lower-limb", "v1-markers");
  EXPECT_EQ(m.segments().size(), 7u);
  EXPECT_EQ(m.joints().size(), 6u);
  EXPECT_EQ(m.num_dof(), 24);
  EXPECT_EQ(m.sensors().size(), 15u);
  for (const Joint& j : m.joints()) EXPECT_EQ(j.type, JointType::kBall);
  EXPECT_EQ(m.segments()[m.root()].name, "Pelvis");
  // Table 9-3 dimensions.
  EXPECT_DOUBLE_EQ(m.segments()[m.FindSegment("LThigh")].length_m, 0.4097);
  EXPECT_DOUBLE_EQ(m.segments()[m.FindSegment("RLowerLeg")].length_m, 0.3430);
  EXPECT_NEAR(m.segments()[m.FindSegment("Pelvis")].length_m, 0.1393, 1e-15);
  // Parents come before children.
  for (const Joint& j : m.joints()) EXPECT_LT(j.parent, j.child);
}

TEST(BuiltinModel, SensorSetsLoad) {
  EXPECT_EQ(LoadModel("lower-limb", "v2-combined").sensors().size(), 7u);
  const Model o = LoadModel("lower-limb", "v2-orientation");
  int orientation = 0, combined = 0;
  for (const Sensor& s : o.sensors()) {
    orientation += s.kind == SensorKind::kOrientation;
    combined += s.kind == SensorKind::kCombined;
  }
  EXPECT_EQ(orientation, 6);
  EXPECT_EQ(combined, 1);
  EXPECT_EQ(o.sensors()[o.FindSensor("Pelvis")].segment, o.root());
}

TEST(BuiltinModel, UnknownBuiltinListsChoices) {
  try {
    LoadModel("lower-limbs");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("did you mean lower-limb"));
  }
}

TEST(ModelFile, RoundTripThroughYaml) {
  const Model m = LoadModel("lower-limb", "v2-combined");
  const Model back = BuildModel(ParseModelYaml(ModelToYaml(m, "test"), "roundtrip.yaml"));
  ASSERT_EQ(back.sensors().size(), m.sensors().size());
  for (std::size_t i = 0; i < m.sensors().size(); ++i) {
    EXPECT_EQ(back.sensors()[i].name, m.sensors()[i].name);
    EXPECT_LT((back.sensors()[i].X_segment_sensor.R - m.sensors()[i].X_segment_sensor.R).norm(), 1e-15);
    EXPECT_EQ(back.sensors()[i].X_segment_sensor.p, m.sensors()[i].X_segment_sensor.p);
  }
  for (std::size_t j = 0; j < m.joints().size(); ++j) {
    EXPECT_EQ(back.joints()[j].X_parent_jointP.p, m.joints()[j].X_parent_jointP.p);
  }
}

// Anatomical frames (docs/model-format.md) survive the file and every model copy.
TEST(ModelFile, AnatomicalFramesRoundTrip) {
  const Model m = LoadModel("lower-limb", "v1-markers");
  EXPECT_FALSE(m.segments()[1].R_segment_anatomical) << "the built-in models use the default";
  const Mat3 R = Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Model a = WithAnatomicalFrames(m, {{1, R}});
  const Model back = BuildModel(ParseModelYaml(ModelToYaml(a, "test"), "roundtrip.yaml"));
  ASSERT_TRUE(back.segments()[1].R_segment_anatomical);
  EXPECT_LT((*back.segments()[1].R_segment_anatomical - R).norm(), 1e-12);
  EXPECT_FALSE(back.segments()[2].R_segment_anatomical);
  const Model scaled = ScaleSegments(back, {{"LThigh", 0.5}});
  ASSERT_TRUE(scaled.segments()[1].R_segment_anatomical);
  EXPECT_LT((*scaled.segments()[1].R_segment_anatomical - R).norm(), 1e-12);
}

TEST(ModelFile, ScaleSegmentsMovesDistalJointAndSensors) {
  const Model m = LoadModel("lower-limb", "v1-markers");
  const Model s = ScaleSegments(m, {{"LThigh", 0.45}});
  const int knee = s.FindJoint("LKnee");
  EXPECT_NEAR(s.joints()[knee].X_parent_jointP.p.z(), -0.45, 1e-15);
  EXPECT_DOUBLE_EQ(s.segments()[s.FindSegment("LThigh")].length_m, 0.45);
  const int t1 = s.FindSensor("LThigh1");
  EXPECT_NEAR(s.sensors()[t1].X_segment_sensor.p.z(), -0.20 * 0.45 / 0.4097, 1e-15);
  EXPECT_THROW(ScaleSegments(m, {{"Nope", 0.4}}), InputError);
  EXPECT_THROW(ScaleSegments(m, {{"LThigh", -0.4}}), InputError);
}

// --- Validation: one test per error kind, each asserting that the message names the line.

const char* kHeader = "kinefit_model: 1\nname: t\n";

std::string ErrorOf(const std::string& text) {
  try {
    BuildModel(ParseModelYaml(text, "bad.yaml"));
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ModelValidation, UnknownParent) {
  const std::string e = ErrorOf(std::string(kHeader) +
                                "segments:\n  - {name: A}\n  - {name: B}\n"
                                "joints:\n  - {name: J, parent: Aa, child: B, parent_frame: {position: [0,0,-1]}}\n");
  EXPECT_THAT(e, HasSubstr("bad.yaml:7:"));
  EXPECT_THAT(e, HasSubstr("unknown parent segment 'Aa'"));
  EXPECT_THAT(e, HasSubstr("did you mean A"));
}

TEST(ModelValidation, Cycle) {
  const std::string e = ErrorOf(std::string(kHeader) +
                                "segments:\n  - {name: R}\n  - {name: A}\n  - {name: B}\n"
                                "joints:\n"
                                "  - {name: J1, parent: A, child: B, parent_frame: {position: [0,0,-1]}}\n"
                                "  - {name: J2, parent: B, child: A, parent_frame: {position: [0,0,-1]}}\n");
  EXPECT_THAT(e, HasSubstr("bad.yaml:9:"));
  EXPECT_THAT(e, HasSubstr("cycle"));
}

TEST(ModelValidation, DuplicateName) {
  const std::string e = ErrorOf(std::string(kHeader) + "segments:\n  - {name: A}\n  - {name: A}\n");
  EXPECT_THAT(e, HasSubstr("bad.yaml:5:"));
  EXPECT_THAT(e, HasSubstr("duplicate segment name 'A' (first defined at line 4)"));
}

TEST(ModelValidation, SensorOnUnknownSegment) {
  const std::string e = ErrorOf(std::string(kHeader) +
                                "segments:\n  - {name: Pelvis}\n"
                                "sensors:\n  - {name: S, type: position, segment: Pelvic, position: [0,0,0]}\n");
  EXPECT_THAT(e, HasSubstr("bad.yaml:6:"));
  EXPECT_THAT(e, HasSubstr("sensor 'S' is on an unknown segment 'Pelvic'"));
}

TEST(ModelValidation, NonOrthonormalRotation) {
  const std::string e = ErrorOf(std::string(kHeader) +
                                "segments:\n  - {name: Pelvis}\n"
                                "sensors:\n  - {name: S, type: combined, segment: Pelvis, position: [0,0,0],\n"
                                "      rotation: [[1,0,0],[0,1,0.1],[0,0,1]]}\n");
  EXPECT_THAT(e, HasSubstr("bad.yaml:6:"));
  EXPECT_THAT(e, HasSubstr("not orthonormal"));
}

TEST(ModelValidation, NonOrthonormalAnatomicalRotation) {
  const std::string e = ErrorOf(std::string(kHeader) +
                                "segments:\n  - {name: Pelvis, anatomical_rotation: [[1,0,0],[0,1,0.1],[0,0,1]]}\n");
  EXPECT_THAT(e, HasSubstr("bad.yaml:4:"));
  EXPECT_THAT(e, HasSubstr("segment 'Pelvis' anatomical frame: rotation is not orthonormal"));
}

TEST(ModelValidation, ZeroOrNegativeLength) {
  const std::string neg = ErrorOf(std::string(kHeader) + "segments:\n  - {name: A, length: -0.3}\n");
  EXPECT_THAT(neg, HasSubstr("bad.yaml:4:"));
  EXPECT_THAT(neg, HasSubstr("length must be a positive number"));
  const std::string zero = ErrorOf(std::string(kHeader) +
                                   "segments:\n  - {name: A}\n  - {name: B}\n"
                                   "joints:\n  - {name: J, parent: A, child: B}\n");
  EXPECT_THAT(zero, HasSubstr("bad.yaml:4:"));
  EXPECT_THAT(zero, HasSubstr("zero length"));
}

TEST(ModelValidation, UnknownJointType) {
  const std::string e = ErrorOf(std::string(kHeader) +
                                "segments:\n  - {name: A}\n  - {name: B}\n"
                                "joints:\n  - {name: J, type: slider, parent: A, child: B, parent_frame: {position: [0,0,-1]}}\n");
  EXPECT_THAT(e, HasSubstr("bad.yaml:7:"));
  EXPECT_THAT(e, HasSubstr("unknown joint type 'slider'"));
}

TEST(ModelValidation, UnknownLockAxis) {
  const std::string e = ErrorOf(std::string(kHeader) +
                                "segments:\n  - {name: A}\n  - {name: B}\n"
                                "joints:\n  - {name: J, parent: A, child: B, parent_frame: {position: [0,0,-1]}}\n"
                                "locks:\n  - {joint: J, axis: 4}\n");
  EXPECT_THAT(e, HasSubstr("bad.yaml:9:"));
  EXPECT_THAT(e, HasSubstr("axis must be 1, 2 or 3"));
}

TEST(ModelValidation, UnknownSensorType) {
  const std::string e = ErrorOf(std::string(kHeader) +
                                "segments:\n  - {name: A}\n"
                                "sensors:\n  - {name: S, type: gyro, segment: A}\n");
  EXPECT_THAT(e, HasSubstr("bad.yaml:6:"));
  EXPECT_THAT(e, HasSubstr("unknown sensor type 'gyro'"));
}

TEST(ModelValidation, TwoParents) {
  const std::string e = ErrorOf(std::string(kHeader) +
                                "segments:\n  - {name: A}\n  - {name: B}\n  - {name: C}\n"
                                "joints:\n"
                                "  - {name: J1, parent: A, child: C, parent_frame: {position: [0,0,-1]}}\n"
                                "  - {name: J2, parent: B, child: C, parent_frame: {position: [0,0,-1]}}\n");
  EXPECT_THAT(e, HasSubstr("bad.yaml:9:"));
  EXPECT_THAT(e, HasSubstr("already has a parent"));
}

TEST(ModelValidation, UnknownKeyAndSyntax) {
  const std::string key = ErrorOf(std::string(kHeader) + "segments:\n  - {name: A, lenght: 0.3}\n");
  EXPECT_THAT(key, HasSubstr("bad.yaml:4:"));
  EXPECT_THAT(key, HasSubstr("unknown key 'lenght'; did you mean length?"));
  const std::string syntax = ErrorOf(std::string(kHeader) + "segments:\n  - {name: A\n");
  EXPECT_THAT(syntax, HasSubstr("bad.yaml:"));
  EXPECT_THAT(syntax, HasSubstr("YAML syntax error"));
  EXPECT_THAT(ErrorOf("name: x\n"), HasSubstr("kinefit_model: 1"));
  EXPECT_THAT(ErrorOf(""), HasSubstr("empty"));
}

TEST(ModelValidation, BadNumber) {
  const std::string e = ErrorOf(std::string(kHeader) +
                                "segments:\n  - {name: A}\n"
                                "sensors:\n  - {name: S, type: position, segment: A, position: [0, x, 0]}\n");
  EXPECT_THAT(e, HasSubstr("bad.yaml:6:"));
  EXPECT_THAT(e, HasSubstr("got 'x'"));
}

}  // namespace
}  // namespace kinefit
