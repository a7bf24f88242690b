// The steps of Calibrate (calibration.h), each a function with its own tests; not part of
// the public API. In the order Calibrate runs them:
//   MapExercises → AverageReferencePosture → ChoosePoseSources → CalcAllSourcePoses →
//   HeadingFrame → GivenCentres → FitFunctionalCentre (per joint) → RejectUnmovedJoints →
//   PlaceHingeCentres → MakeReferenceGeometry → BuildSubjectModel → RefineCalibration →
//   ReportJoints / ReportSegments / ReportSensors / ReportExercises.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "kinefit/calibration/calibration.h"
#include "kinefit/calibration/internal.h"
#include "kinefit/calibration/joint_centre.h"

namespace kinefit::calib {

// Keeps the frames of `ex` inside `range`; InputError (naming the exercise and its span)
// when none is.
void CropToTimeRange(const CalibrationOptions::TimeRange& range, ExerciseSamples* ex);

// 1. Each exercise mapped to the model's sensors by name; fills result->exercises (names,
//    sizes, unknown columns) and warns about sensors never seen. Throws InputError when
//    no exercise holds a sensor of the model.
std::vector<ExerciseSamples> MapExercises(const Model& generic, const std::vector<Measurements>& exercises,
                                          const CalibrationOptions& o, CalibrationResult* result);

// 2. The reference posture: every sensor's mean over the reference interval.
struct ReferencePosture {
  std::vector<std::size_t> frames;  // frame indices in the reference exercise
  std::vector<Sample> samples;      // per model sensor; quality 0: not seen in the interval
  std::vector<int> count;           // per model sensor: valid samples averaged
  bool still = true;                // no sensor moved beyond the still_* limits
};
ReferencePosture AverageReferencePosture(const Model& generic, const ExerciseSamples& reference, const CalibrationOptions& o,
                                         CalibrationResult* result);

// 3. A pose source per segment: combined sensor, marker cluster (11.3, its layout taken
//    from the reference posture), orientation + marker, or orientation only.
std::vector<PoseSource> ChoosePoseSources(const Model& generic, const std::vector<Sample>& reference,
                                          std::vector<std::string>* warnings);

// 4. Every source's world pose in every frame of every exercise, and in the reference posture.
struct SourcePoses {
  std::size_t num_segments = 0;
  std::vector<std::vector<Pose>> X;    // [exercise][frame * num_segments + segment]
  std::vector<std::vector<double>> q;  // quality, 0: no pose
  std::vector<std::optional<Pose>> X_reference;  // per segment: mean over the reference interval
  std::size_t frames(std::size_t e) const { return num_segments ? q[e].size() / num_segments : 0; }
  double quality(std::size_t e, std::size_t f, int g) const { return q[e][f * num_segments + static_cast<std::size_t>(g)]; }
  const Pose& pose(std::size_t e, std::size_t f, int g) const { return X[e][f * num_segments + static_cast<std::size_t>(g)]; }
};
SourcePoses CalcAllSourcePoses(const std::vector<PoseSource>& sources, const std::vector<ExerciseSamples>& exercises,
                               const ReferencePosture& reference, int reference_exercise);

// 4b. The marker noise a cluster source shows: σ per coordinate from how its rigid-fit
//     residuals change between consecutive frames (independent noise; soft tissue, which
//     deforms the cluster slowly, hardly counts), and what σ does to the fitted pose.
//     Only clusters: a combined or orientation sensor's own noise is not visible in one frame.
struct SourceNoise {
  bool known = false;
  double sigma_m = 0.0;                // marker noise, per coordinate
  Mat3 cov_rotation = Mat3::Zero();    // of the fitted rotation's small-angle error, rad², source frame
  double var_position_m2 = 0.0;        // of the fitted origin (the centroid), per coordinate
};
std::vector<SourceNoise> EstimateSourceNoise(const std::vector<PoseSource>& sources, const std::vector<ExerciseSamples>& exercises,
                                             const SourcePoses& poses);
// RMS of the change of the relative rotation K→L between two frames from noise alone
// (rad; 0 when either noise is unknown): sqrt(2 (tr Σ_K + tr Σ_L)).
double RelativeRotationNoise(const SourceNoise& K, const SourceNoise& L);
// The bias of the per-joint solution's c_sensorK (6.6, in K's source frame) that noisy
// source rotations cause (errors in variables), to second order in the noise; zero when
// a noise is unknown. Same frames and weights as the fit.
Vec3 PredictedCentreBias(std::span<const Pose> XK, std::span<const Pose> XL, std::span<const double> weights, const Vec3& c_sensorK,
                         const Vec3& c_sensorL, const SourceNoise& noiseK, const SourceNoise& noiseL);

// 5. The heading-aligned upright frame (1-axis lateral, 3-axis up) from the base segment's
//    sensors with their generic placements, as OpenSense's IMU placer does; the world
//    1-axis when they cannot say (with a warning).
struct Heading {
  Mat3 R_world = Mat3::Identity();
  bool measured = false;  // false: the world 1-axis was taken
};
Heading HeadingFrame(const Model& generic, const std::vector<Sample>& reference, const CalibrationOptions& o,
                     std::vector<std::string>* warnings);

// Centres given by the protocol instead of the motion (CalibrationOptions::landmark_centres),
// world, reference posture; per joint.
struct GivenCentre {
  Vec3 x_world = Vec3::Zero();
  std::string description;  // "landmarks LKneeLat, LKneeMed", "regression Harrington 2007 (...)"
  bool regression = false;  // from CalibrationOptions::regression_centres
};
std::vector<std::optional<GivenCentre>> GivenCentres(const Model& generic, const CalibrationOptions& o,
                                                     const ReferencePosture& reference, const std::string& reference_text);

// Regression hip centres (regression.cc). The ISB pelvis frame (Wu 2002) from the ASIS
// and the PSIS midpoint: origin midway between the ASIS, 3rd axis to the right ASIS, 1st
// anterior, 2nd up.
Pose PelvisFrameIsb(const Vec3& left_asis, const Vec3& right_asis, const Vec3& psis_mid);
// ISB (Wu 2002) femur frame: origin at the hip centre, 2-axis from the epicondyles'
// midpoint to the hip, 3-axis in the plane of the epicondyles pointing to the subject's
// right, 1-axis anterior. Tibia frame: origin midway between the malleoli, 2-axis to the
// knee centre, 3-axis in the malleoli's plane to the right. (anatomical.cc)
Pose FemurFrameIsb(const Vec3& hip_centre, const Vec3& lateral_epicondyle, const Vec3& medial_epicondyle, bool right);
Pose TibiaFrameIsb(const Vec3& knee_centre, const Vec3& lateral_malleolus, const Vec3& medial_malleolus, bool right);
// Foot frame (CalibrationOptions::FootLandmarks): origin at the heel, 1-axis from the heel
// to the toe, 3-axis in the plane of that axis and the lateral − medial direction, to the
// subject's right, 2-axis = 3 × 1.
Pose FootFrame(const Vec3& heel, const Vec3& toe, const Vec3& lateral, const Vec3& medial, bool right);
// The centre in that frame (metres); side +1 right, −1 left; leg_length_m 0: not given.
Vec3 HipCentreInPelvisIsb(HipRegression method, double side, double pelvis_width_m, double pelvis_depth_m, double leg_length_m,
                          double marker_radius_m);
// One hip's centre in the world, reference posture. Throws InputError for a joint that is
// not a hip, markers the model or the reference posture lack, Davis without a leg length.
GivenCentre HipCentreByRegression(const Model& generic, const RegressionCentre& rc, const ReferencePosture& reference,
                                  const std::string& reference_text);

// 12. Anatomical frames (Segment::R_segment_anatomical) from the landmarks the options
//     name, in the subject model's segment frames: the pelvis from the regression's ASIS
//     and posterior markers; a segment whose distal joint's centre is the midpoint of two
//     landmarks on it (epicondyles on the thigh, malleoli on the shank) with its long axis
//     from that centre to its proximal joint and its 3-axis along the landmarks to the
//     right; a foot from its FootLandmarks. Returns (segment, rotation) and a description
//     per segment. Throws InputError for foot landmarks that are not markers on that foot.
std::vector<std::pair<int, Mat3>> AnatomicalFramesFromLandmarks(const Model& subject, const CalibrationOptions& o,
                                                                std::vector<std::string>* descriptions);

// Per-joint working data.
struct JointWork {
  bool has_sources = false;
  JointCentreFit fit;
  std::vector<std::vector<std::size_t>> kept;  // per exercise: frame indices used
  int valid = 0;
  double largest_rotation_rad = 0.0;           // relative to the first valid frame
  double selection_threshold = 0.0;            // the frame-selection threshold used (rad or m)
  double marker_noise_m = 0.0;                 // the larger SourceNoise::sigma_m of the two segments (0: unknown)
  double bias_m = 0.0;                         // |PredictedCentreBias| of a functional point centre
  Vec3 x_world_ref = Vec3::Zero();
  Vec3 axis_sourceK = Vec3::Zero();            // unit: principal rotation axis, in K's source frame
  bool hinge = false, located = false;
  bool given = false;                          // centre from GivenCentres
  bool regression = false;                     // ... by a regression
  std::string given_description;               // GivenCentre::description
  std::string message;
  int kept_total() const {
    int n = 0;
    for (const auto& k : kept) n += static_cast<int>(k.size());
    return n;
  }
};

// 6. One joint's functional centre (6.6–6.12) over its informative frames (6.14 or the
//    change of relative rotation); a given centre replaces it, with the motion's gap.
JointWork FitFunctionalCentre(const Model& generic, int joint, const std::vector<PoseSource>& sources, const SourcePoses& poses,
                              const std::vector<SourceNoise>& noise, const ReferencePosture& reference, int reference_exercise,
                              const CalibrationOptions& o, const std::optional<GivenCentre>& given);

// Per joint: how far each Bryant angle ranged (degrees) over all frames where both
// segments have an orientation, given each source's rotation on its segment.
std::vector<Vec3> RangeOfMotion(const Model& model, const std::vector<std::optional<Mat3>>& R_segment_source,
                                const SourcePoses& poses);

// What to do about a joint with few informative frames, from its range of motion: move
// more, or (it did move) lower the frame-selection threshold. Starts with "; ".
std::string FewFramesAdvice(const JointWork& w, const Vec3& rom_deg, const CalibrationOptions& o);

// 7. Joints that did not rotate: an InputError naming them (UnmovedJointPolicy::kError),
//    or a warning each.
void RejectUnmovedJoints(const Model& generic, const std::vector<JointWork>& joints, const std::vector<Vec3>& rom_deg,
                         const CalibrationOptions& o, std::vector<std::string>* warnings);

// 8. Hinge-like joints: the centre on the axis nearest the line through the neighbouring
//    centres (thesis 6.3: knee on the hip–ankle line). PlaceOnAxis returns how far along
//    `dv` (world) the centre x moves, given the neighbours' centres.
double PlaceOnAxis(const Model& generic, const std::vector<JointWork>& joints, int joint,
                   const std::vector<std::optional<Vec3>>& centres, const Vec3& x, const Vec3& dv, std::string* message);
void PlaceHingeCentres(const Model& generic, const SourcePoses& poses, std::vector<JointWork>* joints,
                       std::vector<std::string>* warnings);

// What the reference posture holds, in the world: everything a subject model is built
// from (6.4–6.6). Missing entries fall back to the generic model.
struct ReferenceGeometry {
  std::vector<std::optional<Vec3>> x_joint_world;      // per joint: located centres
  std::vector<std::optional<Vec3>> lateral_ref_world;  // per segment: 1-axis direction override
  std::vector<std::optional<Vec3>> p_sensor_world;     // per sensor
  std::vector<std::optional<Mat3>> R_sensor_world;
  Mat3 R_upright_fallback = Mat3::Identity();          // heading-aligned upright frame (IMU placer)
  std::optional<Vec3> p_root_fallback;                 // root origin when the hips are not located
};

// 9. The reference geometry from the located centres, the sensors in the reference
//    posture and the heading frame.
ReferenceGeometry MakeReferenceGeometry(const Model& generic, const std::vector<JointWork>& joints,
                                        const std::vector<PoseSource>& sources, const SourcePoses& poses,
                                        const ReferencePosture& reference, const Mat3& R_heading, LateralAxis lateral);

struct SubjectModel {
  Model model;
  std::vector<Pose> X_world_segment;  // reference posture
  std::vector<Vec3> x_joint_world;
  std::vector<char> length_calibrated;
};

// The left and right hip joints of the root (by the generic model's lateral offsets), −1: none.
struct HipJoints {
  int left = -1, right = -1;
};
HipJoints FindHipJoints(const Model& generic);

// 10. The subject model from the reference geometry: segment frames (6.4, §2), lengths
//     (6.5), joint reference rotations (identity there), sensor placements (6.6).
SubjectModel BuildSubjectModel(const Model& generic, const Model& placements, const ReferenceGeometry& geo, const Vec3& up,
                               HipJoints hips);

// Functional axes in the world, reference posture, per joint (UnitX where none).
std::vector<Vec3> FunctionalAxesWorld(const Model& generic, const std::vector<JointWork>& joints, const SourcePoses& poses);

// Whether the refinement keeps a joint's centre where the per-joint step put it (given
// centres always, functional point centres unless CalibrationOptions::refine_centres).
bool HeldInRefinement(const JointWork& w, const CalibrationOptions& o);

// The frames the refinement fits: per exercise, those that were informative for any
// joint (so that a long static trial does not outweigh the motion), as (exercise, frame).
std::vector<std::pair<std::size_t, std::size_t>> InformativeFrames(const std::vector<JointWork>& joints,
                                                                    const std::vector<ExerciseSamples>& exercises);

// 11. The global refinement from the per-joint solution: updates *subject and the sensor
//     entries of *geo, fills result->refinement.
void RefineCalibration(const Model& generic, const std::vector<ExerciseSamples>& exercises, const ReferencePosture& reference,
                       const std::vector<JointWork>& joints, const std::vector<Vec3>& axis_world, const CalibrationOptions& o,
                       HipJoints hips, ReferenceGeometry* geo, SubjectModel* subject, CalibrationResult* result);

// 12. Feedback per joint, segment, sensor and exercise.
void ReportJoints(const SubjectModel& subject, const std::vector<JointWork>& joints, const std::vector<Vec3>& axis_world,
                  const std::vector<Vec3>& rom_deg, const std::vector<Vec3>& x_before, CalibrationResult* result);
void ReportSegmentsSensorsExercises(const Model& generic, const SubjectModel& subject, const std::vector<PoseSource>& sources,
                                    const ReferenceGeometry& geo, const ReferencePosture& reference,
                                    const std::vector<JointWork>& joints, const std::vector<ExerciseSamples>& exercises,
                                    CalibrationResult* result);

// A marker cluster that was not rigid in some frames of an exercise.
struct ClusterDeformation {
  int segment = -1;
  std::size_t exercise = 0;
  int frames = 0;
  double first_s = 0.0, last_s = 0.0;
  double largest_m = 0.0;  // the largest change of an inter-marker distance
  std::string pair;        // the two markers of that change
};
// Finds, per cluster source and exercise, the frames whose inter-marker distances differ
// from the reference layout by more than `limit_m`, and drops those source poses.
std::vector<ClusterDeformation> DropDeformedClusterFrames(const Model& generic, const std::vector<PoseSource>& sources,
                                                          const std::vector<ExerciseSamples>& exercises, double limit_m,
                                                          SourcePoses* poses);

// 13. The checks: downgrades the verdicts of result->joints (ReportJoints) that fail one:
//     non-rigid clusters, left/right sides against the measured heading (when there is
//     one), segment lengths, informative frames, range of motion and predicted
//     uncertainty, gaps.
void CheckJoints(const Model& generic, const SubjectModel& subject, const std::vector<JointWork>& joints,
                 const std::vector<ClusterDeformation>& deformed, const std::optional<Mat3>& R_heading_measured,
                 const CalibrationOptions& o, CalibrationResult* result);
// The predicted bias of the per-joint solution from the marker noise that is left in the
// result (none when the refinement moved the centre, CalibrationOptions::refine_centres).
double CentreBiasLeft(const JointCalibration& joint, const CalibrationOptions& o);
// How far from the truth the check vouches a functional point centre to be: the predicted
// bias + 2 × its standard uncertainty. A centre whose markers are noisier than 1.5 ×
// position_sigma_m and whose bias left exceeds its uncertainty is "ok" only while this
// bound stays within max_centre_uncertainty_m.
double VouchedCentreError(const JointCalibration& joint);
// 14. result->problems: untrusted verdicts (generic centres unless accepted by
//     UnmovedJointPolicy::kKeepGeneric), nothing located, a refinement that did not converge.
void CollectProblems(const std::vector<JointWork>& joints, const CalibrationOptions& o, CalibrationResult* result);

std::string Mm(double m);
std::string RomText(const Vec3& rom_deg);

}  // namespace kinefit::calib
