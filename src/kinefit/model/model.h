// The immutable description of a subject: a tree of rigid segments joined by joints,
// the sensors attached to segments, and joint locks (method.md §3).
//
// A Model is built once (from a file or a ModelSpec), validated, and never changed;
// everything that varies per frame lives in State (kinematics/state.h). Indices are
// resolved from names once, here, and never looked up in a loop.
#pragma once

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "kinefit/common/sensor_kind.h"
#include "kinefit/math/pose.h"
#include "kinefit/model/function.h"

namespace kinefit {

// Joint types (docs/model-format.md). Every type but ball and free is, inside, a spatial
// transform: up to three rotations about fixed axes applied in order (body-fixed), then
// three translations along axes of the parent joint frame, each a function of the joint's
// coordinates (OpenSim's CustomJoint, Simbody's FunctionBased mobilizer). So one
// implementation of the transform and its motion subspace serves pins, sliders, universal,
// gimbal, planar, weld and custom joints. Ball joints keep a rotation matrix (no gimbal
// singularity); a free joint is a translation (three coordinates) and a ball.
enum class JointType { kWeld, kRevolute, kPrismatic, kUniversal, kGimbal, kBall, kFree, kPlanar, kCustom };
std::string_view ToString(JointType t);
std::optional<JointType> ParseJointType(std::string_view name);

struct Segment {
  std::string name;
  int parent_joint = -1;          // the joint to the parent segment; -1 for the root
  std::vector<int> child_joints;  // joints to the children, in model order
  double length_m = 0.0;          // see SegmentSpec::length_m
  // The segment's anatomical frame (ISB, Wu 2002: X anterior, Y superior / along the
  // bone, Z to the subject's right), its axes as columns in the segment frame; empty: the
  // built-in convention's axes (X = 2-axis, Y = 3-axis, Z = 1-axis; docs/notation.md).
  std::optional<Mat3> R_segment_anatomical;
};

// One of a spatial transform's six axes: rotations 0..2, translations 3..5.
struct TransformAxis {
  Vec3 axis = Vec3::UnitX();      // unit; in the parent joint frame (rotations: rotated by the earlier ones)
  Function function = Function::Constant(0.0);
  std::vector<int> coordinates;   // model coordinate indices, the function's arguments
};

enum class CoordinateUnit { kRadian, kMetre };
std::string_view ToString(CoordinateUnit u);

// A named scalar of the posture: an entry of State::q, or, for ball and free joints, one of
// the Bryant 1-2-3 angles of their rotation (derived: no entry in q, written to outputs).
struct Coordinate {
  std::string name;
  CoordinateUnit unit = CoordinateUnit::kRadian;
  int joint = -1;               // owning joint; kRootJoint for the root joint
  int index_in_joint = 0;       // position among the joint's coordinates
  int q_index = -1;             // index into State::q; -1 for derived ball angles
  bool derived = false;
  double default_value = 0.0;
  double range_min = -std::numeric_limits<double>::infinity();
  double range_max = std::numeric_limits<double>::infinity();
  bool clamped = false;         // the range is enforced by the solvers
  bool locked = false;          // held at default_value
  int coupler = -1;             // index into Model::couplers() when this coordinate is dependent
};

// A coordinate that is a function of others (OpenSim's CoordinateCouplerConstraint), held
// exactly: the solver never steps it, it is recomputed from its function.
struct Coupler {
  std::string name;
  int dependent = -1;             // coordinate index
  std::vector<int> independent;   // coordinate indices, the function's arguments
  Function function = Function::Identity();
};

constexpr int kRootJoint = -2;  // Coordinate::joint of the root joint's coordinates
// The most arguments a transform axis' or a coupler's function takes (BuildModel refuses
// more), so that evaluating one needs no allocation.
inline constexpr std::size_t kMaxAxisArguments = 8;

// A joint is a parent frame on the parent segment and a child frame on the child segment;
// its transform X_jointP_jointC(q) places the child frame in the parent frame (for ball
// joints the two origins coincide: a rotation R_jointP_jointC).
struct Joint {
  std::string name;
  JointType type = JointType::kBall;
  int parent = -1;           // segment index; -1 (the world) for the root joint
  int child = -1;            // segment index
  Pose X_parent_jointP;      // the parent's joint frame, in the parent segment frame (world for the root)
  Pose X_child_jointC;       // the child's joint frame, in the child segment frame
  Pose X_jointC_child;       // its inverse, kept because forward kinematics needs it per frame
  int velocity_offset = 0;   // first index of this joint's DOF in the tangent vector
  int num_velocities = 0;    // tangent size: ball 3, free 6, others one per independent coordinate
  std::vector<int> coordinates;  // model coordinate indices, in the type's order
  bool has_rotation_matrix = false;  // ball and free: State::R_jointP_jointC holds the rotation
  // Spatial-transform joints: the six axes (ball/free: unused). Velocity k of such a joint
  // moves its k-th independent coordinate, `velocity_coordinates[k]`.
  std::array<TransformAxis, 6> transform;
  std::vector<int> velocity_coordinates;
};

struct Sensor {
  std::string name;
  SensorKind kind = SensorKind::kPosition;
  int segment = -1;
  Pose X_segment_sensor;     // the body sensor's pose on its segment
};

// Holds a coordinate at a value (thesis 4.6 for ball joints: the rotation about one axis
// of the parent joint frame, i.e. one Bryant angle). Soft: a residual with `stiffness`;
// hard: the DOF is removed from the step.
enum class LockMode { kSoft, kHard };
struct JointLock {
  int coordinate = -1;        // model coordinate index
  int joint = -1;             // its joint (kRootJoint for the root's)
  int axis = 0;               // its index within the joint: 0, 1, 2 = the 1-, 2-, 3-axis of a ball
  double stiffness = 1e7;     // thesis default cGE
  LockMode mode = LockMode::kSoft;
  double t_begin_s = -std::numeric_limits<double>::infinity();  // active on [t_begin_s, t_end_s]
  double t_end_s = std::numeric_limits<double>::infinity();
  double angle_rad = 0.0;     // the prescribed value (rad, or m for a translation)
};

class Model {
 public:
  const std::string& name() const { return name_; }
  const std::vector<Segment>& segments() const { return segments_; }
  const std::vector<Joint>& joints() const { return joints_; }  // between segments; joint k's child is segment k+1
  const Joint& root_joint() const { return root_joint_; }       // world → segment 0; free unless the file says
  const std::vector<Sensor>& sensors() const { return sensors_; }
  const std::vector<JointLock>& locks() const { return locks_; }
  const std::vector<Coordinate>& coordinates() const { return coordinates_; }
  const std::vector<Coupler>& couplers() const { return couplers_; }
  // kRootJoint or a joint index.
  const Joint& joint(int j) const { return j == kRootJoint ? root_joint_ : joints_[static_cast<std::size_t>(j)]; }

  int root() const { return 0; }  // segments are stored parents first; the root is 0
  int num_dof() const { return num_dof_; }  // tangent size: Σ over all joints (root included)
  int num_q() const { return num_q_; }      // scalar coordinates stored in State::q
  // True when every joint is a ball and the root is free with identity frames: the
  // thesis's model, which the penalty solver and functional calibration handle.
  bool IsBallModel() const { return ball_model_; }

  // Index by name, or -1.
  int FindSegment(std::string_view name) const;
  int FindJoint(std::string_view name) const;
  int FindSensor(std::string_view name) const;
  int FindCoordinate(std::string_view name) const;

  // The joints from the root down to `segment` (root-most first; the root joint excluded).
  const std::vector<int>& JointPath(int segment) const { return joint_paths_[segment]; }
  // Sensors on `segment`.
  const std::vector<int>& SensorsOn(int segment) const { return sensors_on_[segment]; }

 private:
  friend class ModelBuilderAccess;
  friend class JointBuilder;
  std::string name_;
  std::vector<Segment> segments_;
  std::vector<Joint> joints_;
  Joint root_joint_;
  std::vector<Sensor> sensors_;
  std::vector<JointLock> locks_;
  std::vector<Coordinate> coordinates_;
  std::vector<Coupler> couplers_;
  std::vector<std::vector<int>> joint_paths_;
  std::vector<std::vector<int>> sensors_on_;
  int num_dof_ = 6;
  int num_q_ = 0;
  bool ball_model_ = true;
};

}  // namespace kinefit
