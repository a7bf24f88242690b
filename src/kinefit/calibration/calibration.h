// Automatic calibration of a subject model from calibration exercises (thesis ch. 6,
// method.md §4), with feedback per joint.
//
//   1. every segment gets a pose source: a combined sensor, a virtual combined sensor
//      fitted to ≥ 3 markers (11.3), or an orientation + a position sensor;
//   2. every ball joint's functional centre from the two segments' sources (6.3–6.12),
//      over the frames that carry information (6.14, or the change of relative rotation);
//      a hinge-like joint gets its axis and a centre on it nearest the line through the
//      neighbouring centres (knee: hip–ankle);
//   3. segment frames in the reference posture (6.4, method.md §2), segment lengths (6.5),
//      joint reference rotations, every sensor's pose on its segment (6.6);
//   4. optionally all of it refined jointly with the postures of the calibration frames
//      (sparse nonlinear least squares; beyond the thesis);
//   5. the initial posture of each exercise (6.8).
// Segments that carry only orientation sensors cannot locate a centre (6.3); their
// sensors are placed from the reference posture as OpenSense's IMU placer does, and the
// generic model's geometry is kept there.
#pragma once

#include <cmath>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "kinefit/kinematics/state.h"
#include "kinefit/model/model.h"
#include "kinefit/motion/measurements.h"

namespace kinefit {

// Which frames of an exercise enter a joint's system (6.6).
enum class FrameSelection {
  kRelativeRotation,  // keep a frame when the relative rotation of the two sensors changed by
                      // more than min_rotation_change_deg since the last kept frame (default)
  kSensorDistance,    // the thesis's criterion (6.14): when the distance between the two
                      // sensors changed by more than epsilon_k_m since the last kept frame
  kAll,               // every frame where both sensors are valid
};

// What to do with a joint that did not rotate enough to locate its centre.
enum class UnmovedJointPolicy {
  kError,        // throw an InputError naming the joints and the range of motion seen (default)
  kKeepGeneric,  // keep the generic model's centre for it, verdict "too little rotation"
};

// The direction the 1-axis of the thigh and shank (the segments either side of a joint
// between two long bones) is orthogonalised from.
enum class LateralAxis {
  kHipLine,         // left-to-right hip centres, for every segment (method.md §2; default)
  kFunctionalAxis,  // the knee's functional flexion axis (thesis 9.6's suggestion)
};

// A joint centre from anatomical landmarks instead of the motion: the mean of these
// position sensors in the reference posture (the femoral epicondyles for a knee, the
// malleoli for an ankle), as static-trial protocols place it. For joints the exercises
// turn about one axis only, such as knees and ankles in walking.
struct LandmarkCentre {
  std::string joint;
  std::vector<std::string> sensors;  // position sensors of the model, seen in the reference posture
};

// Hip centres from pelvic landmarks by a published regression, for recordings without
// functional hip exercises (gait labs' default). The pelvis frame is ISB's (Wu 2002):
// origin midway between the ASIS, 3rd axis towards the right ASIS, 1st anterior in the
// plane of the ASIS and the PSIS midpoint, 2nd up; PW = inter-ASIS distance, PD = distance
// from the ASIS midpoint to the PSIS midpoint, LL = leg length.
enum class HipRegression {
  kHarrington2007,  // Harrington et al. 2007 (J Biomech 40:595): PW and PD; with LL when given
  kDavis1991,       // Davis et al. 1991 (Plug-in Gait): LL (required), PW, marker radius
  kBell1990,        // Bell et al. 1990: fractions of PW
};
std::string_view ToString(HipRegression m);

struct RegressionCentre {
  std::string joint;  // a hip: a joint of the model's root segment
  HipRegression method = HipRegression::kHarrington2007;
  // Position sensors of the model, seen in the reference posture.
  std::string left_asis, right_asis;
  std::vector<std::string> psis;   // one (a sacral marker) or two (their midpoint)
  double leg_length_m = 0.0;       // 0: not given (Davis needs it)
  double marker_radius_m = 0.007;  // Davis: the ASIS markers' radius
};

// A foot's anatomical frame from four markers on it in the reference posture, as gait labs
// define it: X (anterior) from the heel to the toe marker (toe tip or second metatarsal
// head), Z to the subject's right in the plane of X and the lateral and medial markers
// (fifth and first metatarsal heads, or the toe's lateral and medial markers), Y = Z × X
// (up, perpendicular to the sole's long axis). The clinical ankle angles are measured
// from the tibia's frame to this one.
struct FootLandmarks {
  std::string segment;  // the foot segment, e.g. RFoot
  std::string heel, toe, lateral, medial;
};

struct CalibrationOptions {
  // --- reference posture (segment frames, sensor placement, IMU placer) ---
  // The exercise that starts with (or is) the reference posture.
  int reference_exercise = 0;
  // Start of the reference interval in that exercise's time; empty: its first frame.
  std::optional<double> reference_begin_s;
  // Length of the interval averaged for the reference posture. The built-in exercises
  // hold the posture for 1 s; half of it leaves a margin before the motion fades in.
  double reference_duration_s = 0.5;
  // Sensors that move more than this within the reference interval raise a warning.
  double still_position_m = 0.01;
  double still_angle_deg = 3.0;
  // World vertical (against gravity): the 3-axis of pelvis and feet (method.md §2).
  Vec3 up_world = Vec3::UnitZ();
  // The segment whose sensor aligns the heading when hip centres are not available
  // (IMU placer); empty: the model's root.
  std::string base_segment;

  // --- joint centres ---
  FrameSelection frame_selection = FrameSelection::kRelativeRotation;
  // kRelativeRotation threshold. 2° keeps ≈ 200 frames of a 35° hip star at 50 Hz and
  // drops the standing phases, whose noise (≈ 1° with 0.5° sensors) stays below it.
  double min_rotation_change_deg = 2.0;
  // kSensorDistance threshold εK (6.14), metres.
  double epsilon_k_m = 0.002;
  // A singular value of (6.6) below this fraction of the largest counts as ≈ 0; about
  // half the RMS rotation (rad) about the weakest direction, so 0.02 ≈ 2.3°. Pure hinge
  // motion with 0.5° sensor noise gives ≈ 0.006, the built-in knee exercise (10° about
  // axis 2) ≈ 0.05.
  double singular_ratio_tolerance = 0.02;
  // A joint whose range of motion about every axis stays below this gets a warning
  // (the centre is located, but less accurately); the thesis (6.7) asks for large rotations.
  double min_range_of_motion_deg = 30.0;
  UnmovedJointPolicy unmoved_joint = UnmovedJointPolicy::kError;
  // --- checks: a joint that fails one gets a verdict other than "ok" (and the result a
  //     problem, which makes `kinefit calibrate` exit non-zero) ---
  // Fewer informative frames than this do not locate a centre reliably (15 frames of
  // motion put hips 6–11 cm off).
  int min_informative_frames = 30;
  // The centre's standard uncertainty predicted from the gap and the weakest singular
  // value, (RMS gap / √3) / s6; above this the motion did not determine the centre. Also
  // the limit for the bound the check vouches for (predicted noise bias + 2 × that
  // uncertainty) when the bias exceeds the uncertainty ("uncertain: marker noise").
  double max_centre_uncertainty_m = 0.005;
  // Gaps beyond what skin markers give (the thesis saw δmax ≈ 4 cm at the hip; RMS
  // 12 mm on the public functional hips): a slipped marker or a wrong label.
  double max_gap_rms_m = 0.02;
  double max_gap_m = 0.07;
  // A marker cluster whose inter-marker distances change by more than this from the
  // reference posture in some frame is not rigid there: a swapped or wrong label. Those
  // frames are left out of the joint fits, and the joints get "markers inconsistent".
  // Skin changes them by up to 36 mm on the public recordings (a knee marker over 140°
  // of flexion, a midfoot pair in walking).
  double max_cluster_deformation_m = 0.05;
  // Calibrated segment lengths outside [min, max] × the generic model's are implausible
  // (a knee centre without a located hip gave a 1.17 m thigh).
  double min_length_ratio = 0.6, max_length_ratio = 1.6;

  // Joints whose centre comes from landmarks (verdict "from landmarks"); the functional
  // fit still runs for them, and its gap (6.12) with the landmark centre is reported.
  // The refinement keeps these centres fixed on their parent segment.
  std::vector<LandmarkCentre> landmark_centres;
  // Hips whose centre comes from a regression on pelvic landmarks (verdict "from
  // regression"); like landmark centres, the functional fit still runs for the gap and
  // the refinement keeps them where the regression put them.
  std::vector<RegressionCentre> regression_centres;
  // Feet given an anatomical frame from landmarks (otherwise they keep the built-in axes).
  std::vector<FootLandmarks> foot_landmarks;

  // --- segment frames ---
  // Default kHipLine: it is method.md §2's rule, always defined, and the frames it gives
  // do not depend on how well the knee's flexion axis was excited. kFunctionalAxis aligns
  // the knee's 1-axis with its measured flexion axis, which reduces cross-talk of flexion
  // into the other two knee angles on real knees (thesis 9.6).
  LateralAxis lateral_axis = LateralAxis::kHipLine;

  // --- global refinement (beyond the thesis) ---
  // Fit joint centres, segment lengths, sensor placements and the postures of the
  // calibration frames jointly to all measurements (Levenberg–Marquardt on the sparse
  // block structure), starting from the per-joint solution.
  bool refine = true;
  // Whether the refinement may move functional centres that are points (ball joints). Off
  // by default: the per-joint solution is what the method determines (and what other
  // tools report); the refinement then fits the sensor placements (and hinge-like centres
  // along their axis) around it. On: the joint fit may move them too, which removes the
  // per-joint solution's bias from noisy sensor orientations on virtual data, but on real
  // skin markers it trades the centre for soft-tissue motion (knees: 3 cm).
  bool refine_centres = false;
  // Measurement noise the residuals are divided by; only their ratio matters.
  double position_sigma_m = 1e-3;
  double orientation_sigma_deg = 0.5;
  // At most this many frames (all exercises, evenly thinned in time) enter the refinement;
  // its cost grows linearly with them. 1000 frames: ≈ 1 s for 7 segments and 21 markers.
  int refine_max_frames = 1000;
  // The refinement stops when no calibration parameter moves by more than 0.01 mm (or
  // 0.0006°) in an iteration; if it reaches this cap first, the result says "not
  // converged" (warning, RefinementSummary::converged).
  int refine_max_iterations = 100;
  // Called after each refinement iteration (progress output); optional.
  std::function<void(int iteration, int max_iterations)> refine_progress;

  // Per exercise (same order; missing or empty entries: all of it): only its frames with
  // begin ≤ t ≤ end (seconds, the exercise's own time) are used, e.g. a clipped exercise.
  struct TimeRange {
    double begin_s = -INFINITY, end_s = INFINITY;
  };
  std::vector<std::optional<TimeRange>> exercise_time_ranges;

  // Names of the exercises in reports (e.g. file names); missing ones: "exercise N".
  std::vector<std::string> exercise_names;

  // Throws InputError naming the first field that breaks its rule.
  void Validate() const;
};

enum class JointVerdict {
  kOk,                 // "ok"
  kTooLittleRotation,  // "too little rotation" (only with UnmovedJointPolicy::kKeepGeneric)
  kHingeAxisUsed,      // "hinge-like: axis used"
  kNotLocated,         // "not located: generic centre kept" (orientation sensors only)
  kFromLandmarks,      // "from landmarks" (CalibrationOptions::landmark_centres)
  kFromRegression,     // "from regression" (CalibrationOptions::regression_centres; the message names the method)
  // The centre was located, but a check failed (CalibrationOptions, "checks"):
  kFewFrames,          // "too few informative frames"
  kUncertain,          // "uncertain: small motion" (range of motion or predicted uncertainty)
  kNoiseBias,          // "uncertain: marker noise" (the noise biases the per-joint centre more than it scatters it)
  kLargeGap,           // "large gap: check markers"
  kMarkersInconsistent,  // "markers inconsistent: labels swapped?" (a cluster not rigid)
  kImplausible,        // "implausible: ..." (left/right swapped, segment length out of bounds)
};
// Whether a verdict is a result to rely on: ok, hinge-like (axis used), from landmarks or regression.
bool IsTrusted(JointVerdict v);
std::string_view ToString(JointVerdict v);

// A hinge-like joint's axis.
struct JointAxis {
  Vec3 point_parent = Vec3::Zero();      // on the axis, parent segment frame (the chosen centre)
  Vec3 direction_parent = Vec3::UnitX(); // unit, parent segment frame
  Vec3 point_world = Vec3::Zero();       // the same in the world, in the reference posture
  Vec3 direction_world = Vec3::UnitX();
};

struct JointCalibration {
  std::string name, parent, child;
  JointVerdict verdict = JointVerdict::kOk;
  std::string message;                   // one line: why this verdict, what to do
  std::string method;                    // what gave the centre: "functional", "landmarks ...", "regression Harrington 2007", "generic"
  // The centre in both segment frames (the child's frame has its origin there, §2) and in
  // the world in the reference posture.
  Vec3 c_parent = Vec3::Zero();
  Vec3 c_child = Vec3::Zero();
  Vec3 c_world_reference = Vec3::Zero();
  // The per-joint functional fit (6.6–6.12), in the frames of the two pose sources.
  Vec3 c_sensorK = Vec3::Zero(), c_sensorL = Vec3::Zero();
  Eigen::Matrix<double, 6, 1> singular_values = Eigen::Matrix<double, 6, 1>::Zero();  // largest first
  double delta_max_m = 0.0;              // (6.12) over the frames used (from landmarks: of the landmark centre)
  double rms_m = 0.0;
  int frames_used = 0;                   // over all exercises
  std::vector<int> frames_used_per_exercise;
  int frames_valid = 0;                  // frames where both segments had a pose
  Vec3 range_of_motion_deg = Vec3::Zero();  // max − min of the Bryant angles, per joint axis
  double centre_uncertainty_m = 0.0;     // predicted standard uncertainty (ball joints located from motion)
  // The marker noise of the two segments' clusters (σ per coordinate from their rigid-fit
  // residuals, the larger one; 0: not measured, e.g. combined sensors), and the bias it
  // predicts for the per-joint solution (noisy orientations taken as exact shrink the
  // centre towards the sensors; ball joints located from motion).
  double marker_noise_m = 0.0;
  double centre_bias_m = 0.0;
  std::optional<JointAxis> axis;         // the principal rotation axis (hinge-like: its axis)
  double refinement_shift_m = 0.0;       // how far the refinement moved the centre
};

struct SegmentCalibration {
  std::string name;
  double length_m = 0.0;
  bool length_calibrated = false;        // false: taken from the generic model (feet), or partly
  std::string length_note;               // "", "generic", "partly generic: RHip not located"
  std::string pose_source;               // "combined sensor LThigh", "cluster LThigh1, LThigh2, LThigh3", ...
};

struct SensorCalibration {
  std::string name, segment;
  Pose X_segment_sensor;                 // as written to the model
  bool position_calibrated = false;      // false: generic value kept (orientation sensors)
  bool orientation_calibrated = false;
  int reference_frames = 0;              // frames averaged in the reference interval
};

struct ExerciseSummary {
  std::string name;
  std::size_t frames = 0;
  double duration_s = 0.0;
  double rate_hz = 0.0;
  int sensors_matched = 0;               // data columns that are sensors of the model
  std::vector<std::string> unknown_sensors;  // data columns the model does not have (ignored)
  std::vector<int> frames_used_per_joint;    // in model joint order
  State initial_state;                   // the posture of its first frame (6.8), calibrated model
};

struct RefinementSummary {
  bool ran = false;
  std::string note;                      // why it did not run, or how it ended
  bool converged = true;                 // false: it stopped at the iteration cap
  int iterations = 0;
  int frames = 0;
  int parameters = 0;                    // calibration parameters (without the postures)
  double cost_before = 0.0, cost_after = 0.0;
  // Residuals over the refinement frames with postures fitted to the per-joint model
  // (before) and after the joint fit: the tracking error on the calibration data.
  double rms_position_before_m = 0.0, rms_position_after_m = 0.0;
  double rms_orientation_before_deg = 0.0, rms_orientation_after_deg = 0.0;
};

struct CalibrationResult {
  Model model;                           // the calibrated subject model (write it with ModelToYaml)
  std::string generic_model_name;
  std::vector<JointCalibration> joints;  // model joint order
  // Segments given an anatomical (ISB) frame from landmarks, e.g. "RThigh: hip centre,
  // R.Knee.Lat, R.Knee.Med"; the others keep the built-in convention's (docs/notation.md).
  std::vector<std::string> anatomical_frames;
  std::vector<SegmentCalibration> segments;
  std::vector<SensorCalibration> sensors;
  std::vector<ExerciseSummary> exercises;
  RefinementSummary refinement;
  std::string reference;                 // "exercise 1, 0–0.5 s (26 frames)"
  std::vector<std::string> warnings;
  // Why the result must not be trusted as it is: joints with a failed check, nothing
  // located, a refinement that did not converge. Empty: every verdict can be relied on.
  std::vector<std::string> problems;
};

// Calibrates `generic_model` (segments, joints, sensors; the sensors name what the data
// hold) from one or more exercises. Each exercise's sensor names map to the model's
// sensors by name; data columns the model lacks are ignored with a warning. Throws
// InputError for bad options, no usable data, a sensor whose kind in the data differs
// from the model, or (UnmovedJointPolicy::kError) a joint that did not rotate.
CalibrationResult Calibrate(const Model& generic_model, const std::vector<Measurements>& exercises,
                            const CalibrationOptions& options = {});

// The posture of `model` at frame `frame` of `m` from the sensors alone (thesis 6.8):
// every segment's pose from its sensors via their placements, joint rotations as the
// relative rotations. Joints are only approximately closed; a start for IK. Segments
// without an orientation source keep their parent's orientation (joint identity).
State EstimatePosture(const Model& model, const Measurements& m, std::size_t frame);

// The readable per-joint table (and segments, refinement, warnings) for the console.
std::string FormatCalibrationTable(const CalibrationResult& result);
// calibration.json's text, and writing it atomically.
std::string FormatCalibrationJson(const CalibrationResult& result);
void WriteCalibrationJson(const std::filesystem::path& path, const CalibrationResult& result);

}  // namespace kinefit
