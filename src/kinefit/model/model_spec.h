// A model as written in a file or assembled by code, before validation. BuildModel turns
// it into an immutable Model or throws an InputError that names the file and line of
// the offending entry (when the spec came from a file).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "kinefit/model/function.h"
#include "kinefit/model/model.h"

namespace kinefit {

// Where an entry came from, for error messages.
struct SourceRef {
  std::string file;  // empty: built in code
  int line = 0;      // 1-based; 0 = unknown
  std::string Prefix() const;  // "file:line: " or "file: " or ""
};

struct SegmentSpec {
  std::string name;
  // The segment's characteristic length: for a segment with one child joint, by default
  // the distance to it (thigh, shank); with two, the distance between them (pelvis: hip
  // width); otherwise it must be given (foot). Used for scaling and reports.
  std::optional<double> length_m;
  SourceRef at;
  std::optional<Mat3> R_segment_anatomical;  // Segment::R_segment_anatomical
};

// A coordinate of a joint, in the type's order (docs/model-format.md): revolute and
// prismatic 1, universal 2, gimbal 3, planar (rotation, translation 1, translation 2),
// free (translations 1–3, then rotation angles 1–3), ball (its three Bryant angles,
// derived), custom: every coordinate its axes name. Unset fields take defaults.
struct CoordinateSpec {
  std::string name;
  std::string unit;                       // "rad" | "m" | "" (from the axes it drives)
  double default_value = 0.0;
  std::optional<double> range_min, range_max;
  bool clamped = false;
  bool locked = false;
  SourceRef at;
};

// One of a custom joint's six axes (OpenSim's TransformAxis): rotation1..3, translation1..3.
struct TransformAxisSpec {
  Vec3 axis = Vec3::UnitX();
  std::vector<std::string> coordinates;  // the function's arguments
  std::optional<Function> function;      // default: identity of one coordinate, 0 without
};

struct JointSpec {
  std::string name;
  std::string type = "ball";
  std::string parent, child;  // parent "world" or "ground" (and no segment of that name): the root joint
  Pose X_parent_jointP, X_child_jointC;
  std::vector<CoordinateSpec> coordinates;  // empty: default names "<joint>_1", "<joint>_2", …
  std::vector<Vec3> axes;                   // revolute/prismatic 1, universal 2, gimbal 3; empty: defaults
  std::vector<TransformAxisSpec> transform; // custom: exactly 6
  SourceRef at;
};

// A dependent coordinate = function(independent coordinates) (OpenSim's
// CoordinateCouplerConstraint).
struct CouplerSpec {
  std::string name;
  std::string dependent;
  std::vector<std::string> independent;
  Function function = Function::Identity();
  SourceRef at;
};

struct SensorSpec {
  std::string name;
  std::string kind;  // position | orientation | combined
  std::string segment;
  Pose X_segment_sensor;
  SourceRef at;
};

// A lock on a coordinate: either `coordinate` by name, or `joint` and `axis` (1, 2, 3 as
// in files: the joint's first, second, third coordinate; for a ball joint its Bryant axis).
struct LockSpec {
  std::string joint;
  int axis = 1;
  std::string coordinate;
  double stiffness = 1e7;
  std::string mode = "soft";
  double t_begin_s = -std::numeric_limits<double>::infinity();
  double t_end_s = std::numeric_limits<double>::infinity();
  double angle_rad = 0.0;  // the value held: rad, or m for a translation
  SourceRef at;
};

struct ModelSpec {
  std::string name;
  std::vector<SegmentSpec> segments;
  std::vector<JointSpec> joints;
  std::vector<SensorSpec> sensors;
  std::vector<LockSpec> locks;
  std::vector<CouplerSpec> couplers;
  SourceRef at;
};

// Validates and builds. Errors: unknown parent/child segment, cycle, a segment with two
// parents, no root or several roots, duplicate names (segments, joints, sensors,
// coordinates), sensor on an unknown segment, non-orthonormal rotation, zero or negative
// length, unknown joint type, wrong number of coordinates or axes for a type, zero axis,
// unknown coordinate in a transform axis, coupler or lock, a coupler cycle, sensor kind,
// lock axis or lock mode.
Model BuildModel(const ModelSpec& spec);

// The spec a model was built from (round trip: BuildModel(ToSpec(m)) equals m).
ModelSpec ToSpec(const Model& model);

// A copy of `model` with segment lengths changed: every point fixed on that segment
// (child joint frames, sensors) is scaled about the segment origin by new/old length.
Model ScaleSegments(const Model& model, const std::vector<std::pair<std::string, double>>& lengths_m);

// A copy of `model` with these segments' anatomical frames set (by segment index).
Model WithAnatomicalFrames(const Model& model, const std::vector<std::pair<int, Mat3>>& R_segment_anatomical);

// A copy of `model` with its sensors replaced, or with locks added.
Model WithSensors(const Model& model, const std::vector<SensorSpec>& sensors);
Model WithLocks(const Model& model, const std::vector<LockSpec>& locks);

}  // namespace kinefit
