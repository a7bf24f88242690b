#include "kinefit/kinematics/clinical_angles.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/so3.h"

namespace kinefit {

namespace {

Mat3 Rx(double t) { return Eigen::AngleAxisd(t, Vec3::UnitX()).toRotationMatrix(); }
Mat3 Ry(double t) { return Eigen::AngleAxisd(t, Vec3::UnitY()).toRotationMatrix(); }
Mat3 Rz(double t) { return Eigen::AngleAxisd(t, Vec3::UnitZ()).toRotationMatrix(); }

// Per joint kind, the sign that turns JCS angles (right side) into clinical ones:
// flexion of the knee is a negative rotation about the right-pointing axis (the shank's
// distal end moves back); the pelvis's anterior tilt and right-side-up obliquity are
// negative rotations about Z and X.
Vec3 RightSigns(ClinicalJoint joint) {
  switch (joint) {
    case ClinicalJoint::kPelvis: return {-1.0, -1.0, 1.0};
    case ClinicalJoint::kKnee: return {-1.0, 1.0, 1.0};
    case ClinicalJoint::kHip:
    case ClinicalJoint::kAnkle: break;
  }
  return {1.0, 1.0, 1.0};
}

Vec3 Signs(ClinicalJoint joint, Side side) {
  Vec3 s = RightSigns(joint);
  // Mirroring the left side about the sagittal plane keeps rotations about the lateral
  // axis and reverses those about the anterior and the vertical axes.
  if (side == Side::kLeft && joint != ClinicalJoint::kPelvis) s.tail<2>() *= -1.0;
  return s;
}

struct Named {
  ClinicalJoint joint;
  const char* proximal;  // nullptr: the lab
  const char* distal;
  std::array<const char*, 3> labels;  // without the side suffix
};

constexpr std::array<Named, 4> kJoints = {{
    {ClinicalJoint::kPelvis, nullptr, "Pelvis", {"pelvis_tilt", "pelvis_obliquity", "pelvis_rotation"}},
    {ClinicalJoint::kHip, "Pelvis", "Thigh", {"hip_flexion", "hip_adduction", "hip_rotation"}},
    {ClinicalJoint::kKnee, "Thigh", "LowerLeg", {"knee_angle", "knee_adduction", "knee_rotation"}},
    {ClinicalJoint::kAnkle, "LowerLeg", "Foot", {"ankle_angle", "ankle_inversion", "ankle_rotation"}},
}};

// The clinical joints of a model whose segments carry the built-in lower limb's names:
// by joint index (kRootJoint for the pelvis); empty when any is missing.
std::vector<std::pair<int, AngleColumns::Clinical>> FindClinicalJoints(const Model& model) {
  std::vector<std::pair<int, AngleColumns::Clinical>> out;
  if (!model.IsBallModel() || model.segments().empty() || model.segments()[0].name != "Pelvis") return {};
  out.push_back({kRootJoint, {ClinicalJoint::kPelvis, Side::kRight, -1, 0, 0}});
  for (const Side side : {Side::kRight, Side::kLeft}) {
    const std::string prefix = side == Side::kRight ? "R" : "L";
    for (std::size_t k = 1; k < kJoints.size(); ++k) {
      const Named& n = kJoints[k];
      const int p = model.FindSegment(k == 1 ? std::string(n.proximal) : prefix + n.proximal);
      const int d = model.FindSegment(prefix + n.distal);
      if (p < 0 || d < 0) return {};
      const int j = model.segments()[static_cast<std::size_t>(d)].parent_joint;
      if (j < 0 || model.joints()[static_cast<std::size_t>(j)].parent != p) return {};
      out.push_back({j, {n.joint, side, p, d, 0}});
    }
  }
  return out;
}

std::string Label(const AngleColumns::Clinical& c, int axis) {
  const Named& n = kJoints[static_cast<std::size_t>(c.joint)];
  if (c.joint == ClinicalJoint::kPelvis) return n.labels[static_cast<std::size_t>(axis)];
  return std::string(n.labels[static_cast<std::size_t>(axis)]) + (c.side == Side::kRight ? "_r" : "_l");
}

Mat3 WorldAnatomical(const Model& model, const std::vector<Pose>& X_world_segment, int segment) {
  if (segment < 0) return DefaultAnatomicalRotation();
  return X_world_segment[static_cast<std::size_t>(segment)].R * AnatomicalRotation(model.segments()[static_cast<std::size_t>(segment)]);
}

}  // namespace

Vec3 JcsAnglesFromMatrix(const Mat3& R) {
  // R = Rz(a)·Rx(b)·Ry(c): R(2,1) = sin b, R(0,1) = −sin a cos b, R(1,1) = cos a cos b,
  // R(2,0) = −cos b sin c, R(2,2) = cos b cos c.
  const double cb = std::hypot(R(0, 1), R(1, 1));
  const double b = std::atan2(R(2, 1), cb);
  if (cb < 1e-12) return {std::atan2(R(1, 0), R(0, 0)), b, 0.0};
  return {std::atan2(-R(0, 1), R(1, 1)), b, std::atan2(-R(2, 0), R(2, 2))};
}

Mat3 MatrixFromJcsAngles(const Vec3& abc) { return Rz(abc[0]) * Rx(abc[1]) * Ry(abc[2]); }

Vec3 ClinicalFromJcs(ClinicalJoint joint, Side side, const Vec3& jcs) { return Signs(joint, side).cwiseProduct(jcs); }
Vec3 JcsFromClinical(ClinicalJoint joint, Side side, const Vec3& clinical) { return Signs(joint, side).cwiseProduct(clinical); }

Mat3 DefaultAnatomicalRotation() {
  Mat3 R;
  R.col(0) = Vec3::UnitY();  // anterior = the 2-axis
  R.col(1) = Vec3::UnitZ();  // superior = the 3-axis
  R.col(2) = Vec3::UnitX();  // right = the 1-axis
  return R;
}

Mat3 AnatomicalRotation(const Segment& segment) {
  return segment.R_segment_anatomical ? *segment.R_segment_anatomical : DefaultAnatomicalRotation();
}

std::optional<AngleConvention> ParseAngleConvention(std::string_view name) {
  if (name == "clinical") return AngleConvention::kClinical;
  if (name == "bryant") return AngleConvention::kBryant;
  return std::nullopt;
}

std::string_view ToString(AngleConvention c) { return c == AngleConvention::kClinical ? "clinical" : "bryant"; }

AngleColumns AngleColumnsFor(const Model& model, AngleConvention convention) {
  AngleColumns out;
  out.convention = AngleConvention::kBryant;
  const auto clinical = convention == AngleConvention::kClinical ? FindClinicalJoints(model)
                                                                 : std::vector<std::pair<int, AngleColumns::Clinical>>{};
  if (!clinical.empty()) out.convention = AngleConvention::kClinical;
  for (std::size_t k = 0; k < model.coordinates().size(); ++k) {
    const Coordinate& c = model.coordinates()[k];
    const auto it = std::find_if(clinical.begin(), clinical.end(), [&](const auto& x) { return x.first == c.joint; });
    if (it == clinical.end() || !c.derived) {
      out.kept.emplace_back(static_cast<int>(k), static_cast<int>(out.labels.size()));
      out.labels.push_back(c.name);
      out.is_angle.push_back(c.unit == CoordinateUnit::kRadian);
      out.of_root.push_back(c.joint == kRootJoint);
      continue;
    }
    const bool first = c.index_in_joint == (model.joint(c.joint).type == JointType::kFree ? 3 : 0);
    if (!first) continue;
    AngleColumns::Clinical x = it->second;
    x.column = static_cast<int>(out.labels.size());
    for (int a = 0; a < 3; ++a) {
      out.labels.push_back(Label(x, a));
      out.is_angle.push_back(true);
      out.of_root.push_back(x.proximal < 0);
    }
    out.clinical.push_back(x);
  }
  return out;
}

void CalcAngleRow(const Model& model, const AngleColumns& columns, const State& state, const std::vector<Pose>& X_world_segment,
                  Eigen::Ref<Eigen::VectorXd> row) {
  for (const auto& [coordinate, column] : columns.kept) row[column] = CoordinateValue(model, state, coordinate);
  for (const AngleColumns::Clinical& c : columns.clinical) {
    const Mat3 R = WorldAnatomical(model, X_world_segment, c.proximal).transpose() * WorldAnatomical(model, X_world_segment, c.distal);
    row.segment<3>(c.column) = ClinicalFromJcs(c.joint, c.side, JcsAnglesFromMatrix(R));
  }
}

Eigen::MatrixXd AngleRows(const Model& model, const AngleColumns& columns, const std::vector<State>& states) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(states.size()), static_cast<Eigen::Index>(columns.labels.size()));
  KinematicsData data(model);
  Eigen::VectorXd row(out.cols());
  for (std::size_t f = 0; f < states.size(); ++f) {
    CalcForwardKinematics(model, states[f], data);
    CalcAngleRow(model, columns, states[f], data.X_world_segment, row);
    out.row(static_cast<Eigen::Index>(f)) = row.transpose();
  }
  return out;
}

State StateFromAngleRow(const Model& model, const AngleColumns& columns, const Eigen::Ref<const Eigen::VectorXd>& row) {
  State s = State::Reference(model);
  for (const auto& [coordinate, column] : columns.kept) {
    const Coordinate& c = model.coordinates()[static_cast<std::size_t>(coordinate)];
    if (!c.derived) {
      s.q[c.q_index] = row[column];
      continue;
    }
    // A ball's three Bryant angles are consecutive columns: set the rotation at the first.
    const int axis = model.joint(c.joint).type == JointType::kFree ? c.index_in_joint - 3 : c.index_in_joint;
    if (axis == 0) JointRotation(s, c.joint) = MatrixFromBryant123(row.segment<3>(column));
  }
  for (const AngleColumns::Clinical& c : columns.clinical) {
    const Mat3 R_anat = MatrixFromJcsAngles(JcsFromClinical(c.joint, c.side, row.segment<3>(c.column)));
    const Mat3 A_distal = AnatomicalRotation(model.segments()[static_cast<std::size_t>(c.distal)]);
    const Mat3 A_proximal = c.proximal < 0 ? DefaultAnatomicalRotation() : AnatomicalRotation(model.segments()[static_cast<std::size_t>(c.proximal)]);
    // The distal segment's frame in the proximal's (the world for the pelvis), then the
    // joint rotation between the two joint frames.
    const Mat3 R_proximal_distal = A_proximal * R_anat * A_distal.transpose();
    const int j = c.proximal < 0 ? kRootJoint : model.segments()[static_cast<std::size_t>(c.distal)].parent_joint;
    const Joint& joint = model.joint(j);
    JointRotation(s, j) = joint.X_parent_jointP.R.transpose() * R_proximal_distal * joint.X_child_jointC.R;
  }
  EnforceCouplers(model, s);
  return s;
}

}  // namespace kinefit
