#include "kinefit/kinematics/clinical_angles.h"

#include <gtest/gtest.h>

#include <random>

#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/so3.h"
#include "kinefit/model/model_file.h"
#include "kinefit/model/model_spec.h"
#include "kinefit/math/units.h"

namespace kinefit {
namespace {


struct Posed {
  Eigen::VectorXd row;
  std::vector<Pose> X_world_segment;
};

Posed Angles(const Model& m, const AngleColumns& cols, const State& s) {
  KinematicsData d(m);
  CalcForwardKinematics(m, s, d);
  Posed out{Eigen::VectorXd::Zero(static_cast<Eigen::Index>(cols.labels.size())), d.X_world_segment};
  CalcAngleRow(m, cols, s, d.X_world_segment, out.row);
  return out;
}

double Column(const AngleColumns& cols, const Eigen::VectorXd& row, const std::string& label) {
  for (std::size_t k = 0; k < cols.labels.size(); ++k) {
    if (cols.labels[k] == label) return row[static_cast<Eigen::Index>(k)];
  }
  ADD_FAILURE() << "no column " << label;
  return 0.0;
}

TEST(ClinicalAngles, JcsAnglesRoundTripAndGimbalLockIsFinite) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const Vec3 abc(u(rng) * M_PI, u(rng) * 1.5, u(rng) * M_PI);
    EXPECT_LT((JcsAnglesFromMatrix(MatrixFromJcsAngles(abc)) - abc).norm(), 1e-12) << abc.transpose();
  }
  // b = ±90°: only a ± c is defined; c = 0 and the matrix is reproduced.
  for (const double b : {M_PI / 2, -M_PI / 2}) {
    const Mat3 R = MatrixFromJcsAngles({0.3, b, 0.2});
    const Vec3 abc = JcsAnglesFromMatrix(R);
    ASSERT_TRUE(abc.allFinite());
    EXPECT_EQ(abc[2], 0.0);
    EXPECT_LT((MatrixFromJcsAngles(abc) - R).norm(), 1e-9);
  }
}

TEST(ClinicalAngles, ColumnsOfTheBuiltInModels) {
  const Model m = LoadModel("lower-limb", "v1-markers");
  const AngleColumns c = AngleColumnsFor(m, AngleConvention::kClinical);
  EXPECT_EQ(c.convention, AngleConvention::kClinical);
  const std::vector<std::string> expected = {
      "Pelvis_tx",       "Pelvis_ty",       "Pelvis_tz",        "pelvis_tilt",      "pelvis_obliquity",  "pelvis_rotation",
      "hip_flexion_l",   "hip_adduction_l", "hip_rotation_l",   "knee_angle_l",     "knee_adduction_l",  "knee_rotation_l",
      "ankle_angle_l",   "ankle_inversion_l", "ankle_rotation_l", "hip_flexion_r",  "hip_adduction_r",   "hip_rotation_r",
      "knee_angle_r",    "knee_adduction_r", "knee_rotation_r", "ankle_angle_r",    "ankle_inversion_r", "ankle_rotation_r"};
  EXPECT_EQ(c.labels, expected);
  const AngleColumns b = AngleColumnsFor(m, AngleConvention::kBryant);
  EXPECT_EQ(b.convention, AngleConvention::kBryant);
  EXPECT_EQ(b.labels, CoordinateLabels(m));
  // The full body: the legs clinical, the trunk, neck and arms keep their Bryant angles.
  const AngleColumns f = AngleColumnsFor(LoadModel("full-body", ""), AngleConvention::kClinical);
  EXPECT_EQ(f.convention, AngleConvention::kClinical);
  EXPECT_NE(std::find(f.labels.begin(), f.labels.end(), "knee_angle_r"), f.labels.end());
  EXPECT_NE(std::find(f.labels.begin(), f.labels.end(), "Lumbar_1"), f.labels.end());
  EXPECT_EQ(std::find(f.labels.begin(), f.labels.end(), "RKnee_1"), f.labels.end());
}

TEST(ClinicalAngles, OtherModelsKeepBryantColumns) {
  ModelSpec spec;
  spec.name = "arm";
  spec.segments = {{"Upper", 0.3, {}}, {"Fore", 0.25, {}}};
  JointSpec elbow;
  elbow.name = "Elbow";
  elbow.parent = "Upper";
  elbow.child = "Fore";
  elbow.X_parent_jointP.p = Vec3(0, 0, -0.3);
  spec.joints = {elbow};
  const Model m = BuildModel(spec);
  const AngleColumns c = AngleColumnsFor(m, AngleConvention::kClinical);
  EXPECT_EQ(c.convention, AngleConvention::kBryant);
  EXPECT_EQ(c.labels, CoordinateLabels(m));
}

// Hand-built postures of the lower-limb model (1-axis right, 2 forward, 3 up): the
// geometric meaning of each positive angle, on each side.
TEST(ClinicalAngles, PositiveMeansTheSameOnBothSides) {
  const Model m = LoadModel("lower-limb", "v1-markers");
  const AngleColumns cols = AngleColumnsFor(m, AngleConvention::kClinical);
  const double t = 25 * kRadPerDeg;
  struct Case {
    const char* joint;
    int axis;       // rotation of the joint about this segment axis (0: right, 1: forward, 2: up)
    double angle;   // signed, radians
    const char* label;
    double expected;
  };
  // Hip flexion: the knee moves forward. Adduction: the knee moves medially (right leg:
  // towards −1, left: +1). Internal rotation: the front of the thigh turns medially.
  // Knee flexion: the ankle moves back. Varus: the ankle moves medially. Ankle
  // dorsiflexion: the toes rise; inversion: the sole turns medially.
  for (const Case& c : {Case{"RHip", 0, t, "hip_flexion_r", t}, Case{"LHip", 0, t, "hip_flexion_l", t},
                        Case{"RHip", 1, t, "hip_adduction_r", t}, Case{"LHip", 1, -t, "hip_adduction_l", t},
                        Case{"RHip", 2, t, "hip_rotation_r", t}, Case{"LHip", 2, -t, "hip_rotation_l", t},
                        Case{"RKnee", 0, -t, "knee_angle_r", t}, Case{"LKnee", 0, -t, "knee_angle_l", t},
                        Case{"RKnee", 1, t, "knee_adduction_r", t}, Case{"LKnee", 1, -t, "knee_adduction_l", t},
                        Case{"RKnee", 2, t, "knee_rotation_r", t}, Case{"LKnee", 2, -t, "knee_rotation_l", t},
                        Case{"RAnkle", 0, t, "ankle_angle_r", t}, Case{"LAnkle", 0, t, "ankle_angle_l", t},
                        Case{"RAnkle", 1, t, "ankle_inversion_r", t}, Case{"LAnkle", 1, -t, "ankle_inversion_l", t},
                        Case{"RAnkle", 2, t, "ankle_rotation_r", t}, Case{"LAnkle", 2, -t, "ankle_rotation_l", t}}) {
    State s = State::Reference(m);
    s.R_jointP_jointC[static_cast<std::size_t>(m.FindJoint(c.joint))] = AxisRotation(c.axis, c.angle);
    const Posed p = Angles(m, cols, s);
    EXPECT_NEAR(Column(cols, p.row, c.label), c.expected, 1e-12) << c.label;
    // Everything else stays zero.
    for (std::size_t k = 3; k < cols.labels.size(); ++k) {
      if (cols.labels[k] != c.label) EXPECT_NEAR(p.row[static_cast<Eigen::Index>(k)], 0.0, 1e-12) << c.label << " moved " << cols.labels[k];
    }
  }
  // The geometry behind two of them: right hip adduction moves the knee to the left.
  State s = State::Reference(m);
  s.R_jointP_jointC[static_cast<std::size_t>(m.FindJoint("RHip"))] = AxisRotation(1, t);
  KinematicsData d(m);
  CalcForwardKinematics(m, s, d);
  EXPECT_LT(JointCentre(d, m.FindJoint("RKnee")).x(), 0.06965 - 0.1);
  // Pelvis: anterior tilt (its front down), obliquity right side up, rotation right side forward.
  for (const Case& c : {Case{"", 0, -t, "pelvis_tilt", t}, Case{"", 1, -t, "pelvis_obliquity", t}, Case{"", 2, t, "pelvis_rotation", t}}) {
    State p = State::Reference(m);
    p.R_root = AxisRotation(c.axis, c.angle);
    KinematicsData dp(m);
    CalcForwardKinematics(m, p, dp);
    EXPECT_NEAR(Column(cols, Angles(m, cols, p).row, c.label), c.expected, 1e-12) << c.label;
    if (c.axis == 1) EXPECT_GT(JointCentre(dp, m.FindJoint("RHip")).z(), JointCentre(dp, m.FindJoint("LHip")).z());
    if (c.axis == 2) EXPECT_GT(JointCentre(dp, m.FindJoint("RHip")).y(), JointCentre(dp, m.FindJoint("LHip")).y());
    if (c.axis == 0) EXPECT_LT((dp.X_world_segment[0].R * Vec3::UnitY()).z(), 0.0);
  }
}

// Poses built from given clinical angles (any anatomical frames) give them back.
TEST(ClinicalAngles, RecoveredFromPosesBuiltFromThem) {
  Model m = LoadModel("lower-limb", "v1-markers");
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::pair<int, Mat3>> frames;
  for (std::size_t g = 0; g < m.segments().size(); ++g) {
    frames.emplace_back(static_cast<int>(g), DefaultAnatomicalRotation() * MatrixFromBryant123(Vec3(u(rng), u(rng), u(rng)) * 0.2));
  }
  for (const Model& model : {m, WithAnatomicalFrames(m, frames)}) {
    const AngleColumns cols = AngleColumnsFor(model, AngleConvention::kClinical);
    for (int i = 0; i < 50; ++i) {
      Eigen::VectorXd row(static_cast<Eigen::Index>(cols.labels.size()));
      for (Eigen::Index k = 0; k < row.size(); ++k) row[k] = cols.is_angle[static_cast<std::size_t>(k)] ? u(rng) * 1.2 : u(rng);
      const State s = StateFromAngleRow(model, cols, row);
      const Posed p = Angles(model, cols, s);
      EXPECT_LT((p.row - row).cwiseAbs().maxCoeff(), 1e-9) << "trial " << i;
    }
  }
}

// The built-in frames make the clinical angles the Bryant angles with the clinical signs.
TEST(ClinicalAngles, DefaultFramesAreBryantWithClinicalSigns) {
  const Model m = LoadModel("lower-limb", "v1-markers");
  const AngleColumns c = AngleColumnsFor(m, AngleConvention::kClinical), b = AngleColumnsFor(m, AngleConvention::kBryant);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  State s = State::Reference(m);
  for (Mat3& R : s.R_jointP_jointC) R = MatrixFromBryant123({u(rng), u(rng), u(rng)});
  s.R_root = MatrixFromBryant123({u(rng), u(rng), u(rng)});
  const Posed pc = Angles(m, c, s), pb = Angles(m, b, s);
  const auto bry = [&](const std::string& l) { return Column(b, pb.row, l); };
  const auto cli = [&](const std::string& l) { return Column(c, pc.row, l); };
  EXPECT_NEAR(cli("hip_flexion_r"), bry("RHip_1"), 1e-12);
  EXPECT_NEAR(cli("hip_adduction_l"), -bry("LHip_2"), 1e-12);
  EXPECT_NEAR(cli("knee_angle_l"), -bry("LKnee_1"), 1e-12);
  EXPECT_NEAR(cli("knee_rotation_r"), bry("RKnee_3"), 1e-12);
  EXPECT_NEAR(cli("ankle_inversion_r"), bry("RAnkle_2"), 1e-12);
  EXPECT_NEAR(cli("pelvis_tilt"), -bry("Pelvis_1"), 1e-12);
}

// A motion and its mirror image about the sagittal plane give the same angles with the
// sides exchanged (the pelvis's obliquity and rotation, which are about the right side,
// change sign).
TEST(ClinicalAngles, MirroredMotionGivesIdenticalAngles) {
  const Model m = LoadModel("lower-limb", "v1-markers");
  const AngleColumns cols = AngleColumnsFor(m, AngleConvention::kClinical);
  const Mat3 M = Vec3(-1, 1, 1).asDiagonal();  // world and segment 1-axes are lateral
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  for (int i = 0; i < 20; ++i) {
    State s = State::Reference(m);
    for (Mat3& R : s.R_jointP_jointC) R = MatrixFromBryant123({u(rng), u(rng), u(rng)});
    s.R_root = MatrixFromBryant123({u(rng), u(rng), u(rng)});
    State mirrored = s;
    mirrored.R_root = M * s.R_root * M;
    for (const char* j : {"Hip", "Knee", "Ankle"}) {
      const auto l = static_cast<std::size_t>(m.FindJoint(std::string("L") + j)), r = static_cast<std::size_t>(m.FindJoint(std::string("R") + j));
      mirrored.R_jointP_jointC[l] = M * s.R_jointP_jointC[r] * M;
      mirrored.R_jointP_jointC[r] = M * s.R_jointP_jointC[l] * M;
    }
    const Posed a = Angles(m, cols, s), b = Angles(m, cols, mirrored);
    for (std::size_t k = 3; k < cols.labels.size(); ++k) {
      std::string other = cols.labels[k];
      double sign = 1.0;
      if (other.back() == 'r' || other.back() == 'l') {
        other.back() = other.back() == 'r' ? 'l' : 'r';
      } else if (other != "pelvis_tilt") {
        sign = -1.0;
      }
      EXPECT_NEAR(a.row[static_cast<Eigen::Index>(k)], sign * Column(cols, b.row, other), 1e-12) << cols.labels[k];
    }
  }
}

}  // namespace
}  // namespace kinefit
