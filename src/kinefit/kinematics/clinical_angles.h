// Clinical joint angles (docs/notation.md "Clinical angles"): the joint coordinate system
// of Grood & Suntay (1983) as the ISB recommends it (Wu et al. 2002) between anatomical
// frames, signed so that a positive angle means the same on both sides. Pure functions of
// segment poses; the columns of joint-angle files in either convention.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kinefit/kinematics/state.h"
#include "kinefit/math/pose.h"
#include "kinefit/model/model.h"

namespace kinefit {

// Anatomical frames use the ISB axes: X anterior, Y superior (along the bone), Z to the
// subject's right. The JCS angles (a, b, c) of the distal frame seen from the proximal:
// a about the proximal Z (flexion axis), b about the floating axis, c about the distal Y
// (long axis), i.e. R_proximal_distal = Rz(a)·Rx(b)·Ry(c). At b = ±90° only a ± c is
// defined: then c = 0 (never NaN).
Vec3 JcsAnglesFromMatrix(const Mat3& R_proximal_distal);
Mat3 MatrixFromJcsAngles(const Vec3& abc_rad);

enum class ClinicalJoint { kPelvis, kHip, kKnee, kAnkle };
enum class Side { kLeft, kRight };

// (flexion, adduction, internal rotation) — pelvis: (anterior tilt, obliquity with the
// right side up, rotation with the right side forward); knee: flexion, varus, internal;
// ankle: dorsiflexion, inversion, internal — from the JCS angles, and back. The left side
// is mirrored: its adduction and rotation change sign.
Vec3 ClinicalFromJcs(ClinicalJoint joint, Side side, const Vec3& jcs_rad);
Vec3 JcsFromClinical(ClinicalJoint joint, Side side, const Vec3& clinical_rad);

// A segment's anatomical axes in its frame (Segment::R_segment_anatomical, or the
// built-in convention's: X = 2-axis, Y = 3-axis, Z = 1-axis). The lab frame's are the
// same axes of the world (2-axis forward, 3-axis up).
Mat3 AnatomicalRotation(const Segment& segment);
Mat3 DefaultAnatomicalRotation();

enum class AngleConvention { kClinical, kBryant };
std::optional<AngleConvention> ParseAngleConvention(std::string_view name);  // "clinical" | "bryant"
std::string_view ToString(AngleConvention c);

// The columns of a model's joint-angle files (joint_angles.mot, truth.mot). Bryant: one
// per model coordinate (CoordinateLabels). Clinical, for models with the built-in lower
// limb (segments Pelvis, L/RThigh, L/RLowerLeg, L/RFoot joined by ball joints, free
// root): the root's translations, then pelvis_tilt, pelvis_obliquity, pelvis_rotation and
// hip_flexion_r, hip_adduction_r, hip_rotation_r, knee_angle_r, knee_adduction_r,
// knee_rotation_r, ankle_angle_r, ankle_inversion_r, ankle_rotation_r (and _l) in place of
// those joints' Bryant angles; other joints keep theirs. Other models: Bryant.
struct AngleColumns {
  struct Clinical {
    ClinicalJoint joint = ClinicalJoint::kHip;
    Side side = Side::kRight;
    int proximal = -1;  // segment; -1: the lab (pelvis)
    int distal = -1;
    int column = 0;     // first of its three columns
  };
  AngleConvention convention = AngleConvention::kBryant;
  std::vector<std::string> labels;
  std::vector<bool> is_angle;               // radians inside, degrees in files; else metres
  std::vector<bool> of_root;                // the root's (pelvis) columns, not a joint's
  std::vector<Clinical> clinical;
  std::vector<std::pair<int, int>> kept;    // (model coordinate, column) written as they are
};
AngleColumns AngleColumnsFor(const Model& model, AngleConvention convention);

// One row (radians, metres) of a posture and its segment poses; allocates nothing.
void CalcAngleRow(const Model& model, const AngleColumns& columns, const State& state,
                  const std::vector<Pose>& X_world_segment, Eigen::Ref<Eigen::VectorXd> row);

// The rows of a sequence of postures (frames × columns; radians, metres).
Eigen::MatrixXd AngleRows(const Model& model, const AngleColumns& columns, const std::vector<State>& states);

// The posture of a row (the inverse of CalcAngleRow; a clinical row's pelvis position is
// the root's translation).
State StateFromAngleRow(const Model& model, const AngleColumns& columns, const Eigen::Ref<const Eigen::VectorXd>& row);

}  // namespace kinefit
