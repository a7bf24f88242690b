// The OpenSim models in ../shared/data: each loads with the counts its file holds (counted
// independently, by grep, and listed in MANIFEST.md), the same model saved in two format
// versions gives the same spec, and OpenSim's own .mot columns are the CoordinateSet order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "kinefit/common/files.h"
#include "kinefit/io/sto.h"
#include "kinefit/opensim/osim_model.h"
#include "test_util.h"

namespace kinefit::opensim {
namespace {

using kinefit::testing::SharedData;

struct Counts {
  const char* file;
  std::size_t segments, joints, coordinates, markers, couplers, offset_frames;
  std::map<std::string, int> joint_types;
};

// Bodies without ground, joints, <Coordinate> elements, <Marker> elements,
// CoordinateCouplerConstraints and PhysicalOffsetFrames, as grep counts them in each file.
const Counts kModels[] = {
    {"opensim/models/Rajagopal2016.osim", 22, 22, 39, 66, 2, 44, {{"custom", 10}, {"revolute", 10}, {"universal", 2}}},
    {"opensim/models/arm26.osim", 3, 3, 2, 3, 0, 6, {{"custom", 2}, {"weld", 1}}},
    // Its r_acromion is fixed to ground: kinefit leaves it out with a warning.
    {"opensim/models/arm26_v30000.osim", 2, 2, 2, 2, 0, 0, {{"custom", 2}}},
    {"opensim/models/double_pendulum.osim", 2, 2, 2, 0, 0, 5, {{"revolute", 2}}},
    {"opensim/models/gait2354_simbody.osim", 12, 12, 23, 0, 0, 24, {{"custom", 12}}},
    {"opensim/models/leg6dof9musc.osim", 7, 7, 7, 12, 1, 14, {{"custom", 5}, {"weld", 2}}},
    {"opensim/models/leg6dof9musc_v20303.osim", 7, 7, 7, 12, 1, 0, {{"custom", 5}, {"weld", 2}}},
    {"opensim/gait2392/subject01_simbody.osim", 12, 12, 23, 39, 0, 24, {{"custom", 12}}},
    {"gait/opensim-gait2354/subject01_simbody.osim", 12, 12, 23, 39, 0, 24, {{"custom", 12}}},
    {"gait/opensim-gait2354/subject01_scaledOnly.osim", 12, 12, 23, 39, 0, 24, {{"custom", 12}}},
    {"imu/opensense/Rajagopal2015_opensense.osim", 22, 22, 39, 0, 2, 44, {{"custom", 10}, {"revolute", 10}, {"universal", 2}}},
};

std::size_t CoordinateCount(const ModelSpec& spec) {
  std::size_t n = 0;
  for (const auto& j : spec.joints) n += j.coordinates.size();
  return n;
}

TEST(OsimShared, EveryModelLoadsWithTheCountsOfItsFile) {
  for (const Counts& m : kModels) {
    SCOPED_TRACE(m.file);
    const auto path = SharedData(m.file);
    KINEFIT_REQUIRE_SHARED(path);
    const OsimModel model = ReadOsim(path.string());
    EXPECT_EQ(model.spec.segments.size(), m.segments);
    EXPECT_EQ(model.spec.joints.size(), m.joints);
    EXPECT_EQ(CoordinateCount(model.spec), m.coordinates);
    EXPECT_EQ(model.coordinates.size(), m.coordinates);
    // Every coordinate an axis or joint needs is one the file defines (none made up).
    for (const auto& c : model.coordinates) EXPECT_EQ(c.name.find("_coord_"), std::string::npos) << c.name;
    EXPECT_EQ(model.spec.sensors.size(), m.markers);
    EXPECT_EQ(model.marker_fixed.size(), m.markers);
    EXPECT_EQ(model.spec.couplers.size(), m.couplers);
    EXPECT_EQ(model.frames.size(), m.offset_frames);
    std::map<std::string, int> types;
    for (const auto& j : model.spec.joints) ++types[j.type];
    EXPECT_EQ(types, m.joint_types);
    // Exactly one joint from ground (every shared model is a single tree).
    EXPECT_EQ(std::count_if(model.spec.joints.begin(), model.spec.joints.end(),
                            [](const JointSpec& j) { return j.parent == "ground"; }),
              1);
    // OpenSim's ground is y-up: gravity (0, −9.8066…, 0).
    EXPECT_NEAR(model.up.y(), 1.0, 1e-15);
    EXPECT_NEAR(model.gravity.y(), -9.8066, 1e-4);
  }
}

TEST(OsimShared, NonKinematicPartsAreIgnoredWithOneLine) {
  const auto path = SharedData("opensim/models/Rajagopal2016.osim");
  KINEFIT_REQUIRE_SHARED(path);
  const OsimModel model = ReadOsim(path.string());
  ASSERT_FALSE(model.warnings.empty());
  // 80 Millard2012EquilibriumMuscle and 17 CoordinateActuator in its ForceSet.
  EXPECT_NE(model.warnings[0].find("ForceSet (97)"), std::string::npos) << model.warnings[0];
  EXPECT_EQ(std::count_if(model.warnings.begin(), model.warnings.end(),
                          [](const std::string& w) { return w.find("not kinematics") != std::string::npos; }),
            1);
}

// The .mot OpenSim's IK wrote for this model names the coordinates in CoordinateSet order.
void ExpectMotColumnsAreCoordinateOrder(const char* model_file, const char* mot_file) {
  const auto model_path = SharedData(model_file);
  const auto mot_path = SharedData(mot_file);
  KINEFIT_REQUIRE_SHARED(model_path);
  KINEFIT_REQUIRE_SHARED(mot_path);
  const OsimModel model = ReadOsim(model_path.string());
  std::vector<std::string> names;
  for (const auto& c : model.coordinates) names.push_back(c.name);
  EXPECT_EQ(names, io::ReadSto(mot_path).labels);
}

TEST(OsimShared, CoordinateOrderIsTheColumnOrderOfOpenSimsMotionFiles) {
  ExpectMotColumnsAreCoordinateOrder("gait/opensim-gait2354/subject01_simbody.osim",
                                     "gait/opensim-gait2354/subject01_walk1_ik.mot");
  ExpectMotColumnsAreCoordinateOrder("opensim/gait2392/subject01_simbody.osim",
                                     "opensim/gait2392/subject01_walk1_ik.mot");
}

const CoordinateSpec& FindCoordinate(const ModelSpec& spec, const std::string& name) {
  for (const auto& j : spec.joints) {
    for (const auto& c : j.coordinates) {
      if (c.name == name) return c;
    }
  }
  ADD_FAILURE() << "no coordinate " << name;
  static const CoordinateSpec none;
  return none;
}

const JointSpec& FindJoint(const ModelSpec& spec, const std::string& name) {
  for (const auto& j : spec.joints) {
    if (j.name == name) return j;
  }
  ADD_FAILURE() << "no joint " << name;
  static const JointSpec none;
  return none;
}

TEST(OsimShared, Gait2354CoordinatesHaveTheFilesRangesAndUnits) {
  const auto path = SharedData("gait/opensim-gait2354/subject01_simbody.osim");
  KINEFIT_REQUIRE_SHARED(path);
  const OsimModel model = ReadOsim(path.string());
  const auto& knee = FindCoordinate(model.spec, "knee_angle_r");
  EXPECT_EQ(knee.unit, "rad");
  EXPECT_DOUBLE_EQ(*knee.range_min, -2.0943950999999998);
  EXPECT_DOUBLE_EQ(*knee.range_max, 0.17453293);
  EXPECT_FALSE(knee.clamped);
  EXPECT_FALSE(knee.locked);
  const auto& tx = FindCoordinate(model.spec, "pelvis_tx");
  EXPECT_EQ(tx.unit, "m");
  EXPECT_DOUBLE_EQ(*tx.range_min, -5.0);
  EXPECT_DOUBLE_EQ(*tx.range_max, 5.0);
  EXPECT_EQ(model.FindCoordinate("pelvis_tx")->motion, MotionType::kTranslational);
  EXPECT_EQ(model.FindCoordinate("knee_angle_r")->motion, MotionType::kRotational);
  EXPECT_EQ(model.FindCoordinate("mtp_angle_r")->motion, MotionType::kRotational);
}

// A spline passes through its knots exactly: the knee's anterior translation (SimmSpline,
// scaled by the Scale tool's MultiplierFunction, 1.14724) at the file's knots.
TEST(OsimShared, Gait2354KneeTranslationSplinesPassThroughTheirKnots) {
  const auto path = SharedData("gait/opensim-gait2354/subject01_simbody.osim");
  KINEFIT_REQUIRE_SHARED(path);
  const OsimModel model = ReadOsim(path.string());
  const JointSpec& knee = FindJoint(model.spec, "knee_r");
  ASSERT_EQ(knee.type, "custom");
  ASSERT_EQ(knee.transform.size(), 6u);
  const TransformAxisSpec& t1 = knee.transform[3];
  EXPECT_EQ(t1.coordinates, std::vector<std::string>{"knee_angle_r"});
  EXPECT_EQ(t1.axis, Vec3::UnitX());
  ASSERT_TRUE(t1.function);
  EXPECT_EQ(t1.function->kind(), FunctionKind::kMultiplier);
  const double scale = 1.14724;
  const std::pair<double, double> knots[] = {{-2.0944, -0.0032}, {-1.0472, 0.0041}, {0.197344, -0.005227},
                                             {2.0944, -0.00525}};
  for (const auto& [x, y] : knots) EXPECT_NEAR(t1.function->Evaluate(x), scale * y, 1e-15) << x;
  // Unscaled in the generic model (gait2354_simbody.osim), written without a wrapper.
  const auto generic_path = SharedData("opensim/models/gait2354_simbody.osim");
  const OsimModel generic = ReadOsim(generic_path.string());
  const TransformAxisSpec& t2 = FindJoint(generic.spec, "knee_r").transform[4];
  ASSERT_TRUE(t2.function);
  EXPECT_EQ(t2.function->kind(), FunctionKind::kNaturalCubicSpline);
  EXPECT_DOUBLE_EQ(t2.function->Evaluate(-0.523599), -0.399);
  EXPECT_DOUBLE_EQ(t2.function->Evaluate(0.159149), -0.395264);
  // Rotation 2 and 3 are constant 0, rotation 1 the identity of the knee angle.
  EXPECT_EQ(FindJoint(generic.spec, "knee_r").transform[1].function->kind(), FunctionKind::kConstant);
  EXPECT_TRUE(FindJoint(generic.spec, "knee_r").transform[0].function->IsIdentity());
}

void ExpectPoseNear(const Pose& a, const Pose& b, double tol, const std::string& what) {
  EXPECT_LT((a.R - b.R).cwiseAbs().maxCoeff(), tol) << what;
  EXPECT_LT((a.p - b.p).cwiseAbs().maxCoeff(), tol) << what << ": " << a.p.transpose() << " vs " << b.p.transpose();
}

void ExpectFunctionsAgree(const std::optional<Function>& a, const std::optional<Function>& b, const std::string& what) {
  ASSERT_EQ(a.has_value(), b.has_value()) << what;
  if (!a) return;
  ASSERT_EQ(a->num_arguments(), b->num_arguments()) << what;
  if (a->num_arguments() > 1) return;
  for (double x = -2.5; x <= 2.5; x += 0.125) EXPECT_NEAR(a->Evaluate(x), b->Evaluate(x), 1e-12) << what << " at " << x;
}

void ExpectCoordinatesEqual(const CoordinateSpec& a, const CoordinateSpec& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.unit, b.unit) << a.name;
  EXPECT_NEAR(a.default_value, b.default_value, 1e-12) << a.name;
  EXPECT_NEAR(a.range_min.value_or(0), b.range_min.value_or(0), 1e-12) << a.name;
  EXPECT_NEAR(a.range_max.value_or(0), b.range_max.value_or(0), 1e-12) << a.name;
  EXPECT_EQ(a.clamped, b.clamped) << a.name;
  EXPECT_EQ(a.locked, b.locked) << a.name;
}

void ExpectJointsEquivalent(const JointSpec& a, const JointSpec& b) {
  SCOPED_TRACE(a.name);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.type, b.type);
  EXPECT_EQ(a.parent, b.parent);
  EXPECT_EQ(a.child, b.child);
  ExpectPoseNear(a.X_parent_jointP, b.X_parent_jointP, 1e-12, "parent frame");
  ExpectPoseNear(a.X_child_jointC, b.X_child_jointC, 1e-12, "child frame");
  ASSERT_EQ(a.coordinates.size(), b.coordinates.size());
  for (std::size_t i = 0; i < a.coordinates.size(); ++i) ExpectCoordinatesEqual(a.coordinates[i], b.coordinates[i]);
  ASSERT_EQ(a.transform.size(), b.transform.size());
  for (std::size_t i = 0; i < a.transform.size(); ++i) {
    EXPECT_LT((a.transform[i].axis - b.transform[i].axis).norm(), 1e-12) << "axis " << i;
    EXPECT_EQ(a.transform[i].coordinates, b.transform[i].coordinates) << "axis " << i;
    ExpectFunctionsAgree(a.transform[i].function, b.transform[i].function, a.name + " axis " + std::to_string(i));
  }
}

void ExpectMarkersAgree(const SensorSpec& a, const SensorSpec& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.segment, b.segment) << a.name;
  ExpectPoseNear(a.X_segment_sensor, b.X_segment_sensor, 1e-12, a.name);
}

// The same model in format 4.x (first) and an older one (second).
std::pair<OsimModel, OsimModel> ReadPair(const char* new_file, const char* old_file) {
  return {ReadOsim(SharedData(new_file).string()), ReadOsim(SharedData(old_file).string())};
}

TEST(OsimShared, Leg6Dof9MuscGivesTheSameSpecInFormats40000And20303) {
  KINEFIT_REQUIRE_SHARED(SharedData("opensim/models/leg6dof9musc.osim"));
  const auto [a, b] = ReadPair("opensim/models/leg6dof9musc.osim", "opensim/models/leg6dof9musc_v20303.osim");
  EXPECT_EQ(a.version, 40000);
  EXPECT_EQ(b.version, 20303);
  ASSERT_EQ(a.spec.joints.size(), b.spec.joints.size());
  for (std::size_t i = 0; i < a.spec.joints.size(); ++i) ExpectJointsEquivalent(a.spec.joints[i], b.spec.joints[i]);
  ASSERT_EQ(a.spec.sensors.size(), b.spec.sensors.size());
  for (std::size_t i = 0; i < a.spec.sensors.size(); ++i) ExpectMarkersAgree(a.spec.sensors[i], b.spec.sensors[i]);
  ASSERT_EQ(a.spec.couplers.size(), 1u);
  ASSERT_EQ(b.spec.couplers.size(), 1u);
  EXPECT_EQ(a.spec.couplers[0].dependent, "knee_angle_pat_r");
  EXPECT_EQ(b.spec.couplers[0].dependent, "knee_angle_pat_r");
  EXPECT_EQ(a.spec.couplers[0].independent, std::vector<std::string>{"knee_angle_r"});
  EXPECT_EQ(b.spec.couplers[0].independent, std::vector<std::string>{"knee_angle_r"});
  ExpectFunctionsAgree(a.spec.couplers[0].function, b.spec.couplers[0].function, "coupler");
  std::vector<std::string> names_a, names_b;
  for (const auto& c : a.coordinates) names_a.push_back(c.name);
  for (const auto& c : b.coordinates) names_b.push_back(c.name);
  EXPECT_EQ(names_a, names_b);
}

// arm26.osim (4.x) adds a body "base" welded 0.8 m above ground where arm26_v30000.osim
// hangs the shoulder from ground directly; past that weld the two are the same model.
TEST(OsimShared, Arm26GivesTheSameSpecInFormats40000And30000) {
  KINEFIT_REQUIRE_SHARED(SharedData("opensim/models/arm26.osim"));
  const auto [a, b] = ReadPair("opensim/models/arm26.osim", "opensim/models/arm26_v30000.osim");
  EXPECT_EQ(b.version, 30000);
  const JointSpec& weld = FindJoint(a.spec, "offset");
  EXPECT_EQ(weld.type, "weld");
  EXPECT_EQ(weld.parent, "ground");
  EXPECT_EQ(weld.child, "base");
  ExpectPoseNear(weld.X_parent_jointP, Pose{Mat3::Identity(), Vec3(0, 0.8, 0)}, 1e-15, "weld");

  JointSpec shoulder_a = FindJoint(a.spec, "r_shoulder");
  EXPECT_EQ(shoulder_a.parent, "base");
  shoulder_a.parent = "ground";
  shoulder_a.X_parent_jointP = weld.X_parent_jointP * weld.X_child_jointC.Inverse() * shoulder_a.X_parent_jointP;
  shoulder_a.X_parent_jointP.p.y() -= 0.8;
  ExpectJointsEquivalent(shoulder_a, FindJoint(b.spec, "r_shoulder"));
  ExpectJointsEquivalent(FindJoint(a.spec, "r_elbow"), FindJoint(b.spec, "r_elbow"));
  // Markers on bodies agree; the one on ground in the old file is left out with a warning.
  ASSERT_EQ(b.spec.sensors.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) ExpectMarkersAgree(a.spec.sensors[i + 1], b.spec.sensors[i]);
  EXPECT_TRUE(std::any_of(b.warnings.begin(), b.warnings.end(), [](const std::string& w) {
    return w.find("r_acromion") != std::string::npos && w.find("ground") != std::string::npos;
  }));
}

// Rajagopal's ankle: a PinJoint between offset frames with translation and orientation.
TEST(OsimShared, RajagopalPinJointFramesComposeTheOffsetFrames) {
  const auto path = SharedData("opensim/models/Rajagopal2016.osim");
  KINEFIT_REQUIRE_SHARED(path);
  const OsimModel model = ReadOsim(path.string());
  const JointSpec& ankle = FindJoint(model.spec, "ankle_r");
  EXPECT_EQ(ankle.type, "revolute");
  EXPECT_EQ(ankle.parent, "tibia_r");
  EXPECT_EQ(ankle.child, "talus_r");
  ASSERT_EQ(ankle.axes.size(), 1u);
  EXPECT_EQ(ankle.axes[0], Vec3::UnitZ());
  // tibia_r_offset: translation (-0.01, -0.4, 0), orientation (0.175895, -0.105208, 0.0186622)
  // body-fixed X-Y-Z: R = Rx(a)·Ry(b)·Rz(c).
  const double a = 0.175895, b = -0.105208, c = 0.0186622;
  const Mat3 R = (Eigen::AngleAxisd(a, Vec3::UnitX()) * Eigen::AngleAxisd(b, Vec3::UnitY()) *
                  Eigen::AngleAxisd(c, Vec3::UnitZ()))
                     .toRotationMatrix();
  ExpectPoseNear(ankle.X_parent_jointP, Pose{R, Vec3(-0.01, -0.4, 0)}, 1e-15, "tibia_r_offset");
  const auto& angle = FindCoordinate(model.spec, "ankle_angle_r");
  EXPECT_DOUBLE_EQ(*angle.range_min, -0.69813170000000002);
  EXPECT_DOUBLE_EQ(*angle.range_max, 0.52359878000000004);
  EXPECT_TRUE(angle.clamped);
  EXPECT_TRUE(FindCoordinate(model.spec, "subtalar_angle_r").locked);
  ASSERT_EQ(model.spec.couplers.size(), 2u);
  EXPECT_EQ(model.spec.couplers[0].dependent, "knee_angle_r_beta");
  EXPECT_EQ(model.spec.couplers[0].independent, std::vector<std::string>{"knee_angle_r"});
  EXPECT_TRUE(model.spec.couplers[0].function.IsIdentity());
}

}  // namespace
}  // namespace kinefit::opensim

namespace kinefit::opensim {
namespace {

// Damaged files (cut short anywhere, or with a number garbled) fail with an InputError
// that locates the damage, never with another exception or a crash.
TEST(OsimShared, DamagedFilesFailWithLocatedInputErrors) {
  const auto path = kinefit::testing::SharedData("opensim/models/leg6dof9musc.osim");
  KINEFIT_REQUIRE_SHARED(path);
  const std::string text = ReadFile(path);
  for (std::size_t cut = 1; cut < text.size(); cut += text.size() / 97) {
    EXPECT_TRUE(kinefit::testing::ThrowsInputError([&] { ParseOsim(text.substr(0, cut), "cut.osim"); },
                                                   {"cut.osim:"}))
        << "cut at byte " << cut;
  }
  int located = 0;
  for (std::size_t at = text.find("<location>"); at != std::string::npos; at = text.find("<location>", at + 1)) {
    std::string garbled = text;
    garbled[at + 10] = '#';
    try {
      ParseOsim(garbled, "g.osim");  // a <location> of a part kinefit ignores
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("g.osim:"), std::string::npos) << e.what();
      ++located;
    }
  }
  EXPECT_EQ(located, 12);  // the 12 markers' locations; the muscles' path points are not read
}

}  // namespace
}  // namespace kinefit::opensim
