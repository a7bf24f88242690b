// The immutable description of a subject: a tree of rigid segments joined by joints,
// the sensors attached to segments, and joint locks (method.md §3).
//
// A Model is built once (from a file or a ModelSpec), validated, and never changed;
// everything that varies per frame lives in State (kinematics/state.h). Indices are
// resolved from names once, here, and never looked up in a loop.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "kinefit/common/sensor_kind.h"
#include "kinefit/math/pose.h"

namespace kinefit {

// Joint types. Adding one (hinge, universal) means: a value here, its DOF in JointDof,
// its motion subspace in kinematics/jacobian.cc, and its name in model_file.cc.
enum class JointType { kBall };

constexpr int JointDof(JointType t) {
  switch (t) {
    case JointType::kBall: return 3;
  }
  return 0;
}
std::string_view ToString(JointType t);

struct Segment {
  std::string name;
  int parent_joint = -1;          // the joint to the parent segment; -1 for the root
  std::vector<int> child_joints;  // joints to the children, in model order
  double length_m = 0.0;          // see SegmentSpec::length_m
};

// A joint is two frames, one on each segment, whose origins coincide; the joint rotation
// R_jointP_jointC is the child's joint frame seen from the parent's (method.md §3).
struct Joint {
  std::string name;
  JointType type = JointType::kBall;
  int parent = -1;           // segment index
  int child = -1;            // segment index
  Pose X_parent_jointP;      // the parent's joint frame, in the parent segment frame
  Pose X_child_jointC;       // the child's joint frame, in the child segment frame
  Pose X_jointC_child;       // its inverse, kept because forward kinematics needs it per frame
  int velocity_offset = 0;   // first index of this joint's DOF in the tangent vector
};

struct Sensor {
  std::string name;
  SensorKind kind = SensorKind::kPosition;
  int segment = -1;
  Pose X_segment_sensor;     // the body sensor's pose on its segment
};

// Locks the rotation of a joint about one axis of the parent joint frame (thesis 4.6).
// Soft: a residual on that axis's angle with `stiffness`; hard: the DOF is removed.
enum class LockMode { kSoft, kHard };
struct JointLock {
  int joint = -1;
  int axis = 0;               // 0, 1, 2 = the 1-, 2-, 3-axis
  double stiffness = 1e7;     // thesis default cGE
  LockMode mode = LockMode::kSoft;
  double t_begin_s = -std::numeric_limits<double>::infinity();  // active on [t_begin_s, t_end_s]
  double t_end_s = std::numeric_limits<double>::infinity();
  double angle_rad = 0.0;     // the prescribed angle about the locked axis
};

class Model {
 public:
  const std::string& name() const { return name_; }
  const std::vector<Segment>& segments() const { return segments_; }
  const std::vector<Joint>& joints() const { return joints_; }
  const std::vector<Sensor>& sensors() const { return sensors_; }
  const std::vector<JointLock>& locks() const { return locks_; }

  int root() const { return 0; }  // segments are stored parents first; the root is 0
  int num_dof() const { return num_dof_; }  // 6 (free root) + Σ joint DOF

  // Index by name, or -1.
  int FindSegment(std::string_view name) const;
  int FindJoint(std::string_view name) const;
  int FindSensor(std::string_view name) const;

  // The joints from the root down to `segment` (root-most first).
  const std::vector<int>& JointPath(int segment) const { return joint_paths_[segment]; }
  // Sensors on `segment`.
  const std::vector<int>& SensorsOn(int segment) const { return sensors_on_[segment]; }

 private:
  friend class ModelBuilderAccess;
  std::string name_;
  std::vector<Segment> segments_;
  std::vector<Joint> joints_;
  std::vector<Sensor> sensors_;
  std::vector<JointLock> locks_;
  std::vector<std::vector<int>> joint_paths_;
  std::vector<std::vector<int>> sensors_on_;
  int num_dof_ = 6;
};

}  // namespace kinefit
