// A model as written in a file or assembled by code, before validation. BuildModel turns
// it into an immutable Model or throws an InputError that names the file and line of
// the offending entry (when the spec came from a file).
#pragma once

#include <optional>
#include <string>
#include <vector>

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
};

struct JointSpec {
  std::string name;
  std::string type = "ball";
  std::string parent, child;
  Pose X_parent_jointP, X_child_jointC;
  SourceRef at;
};

struct SensorSpec {
  std::string name;
  std::string kind;  // position | orientation | combined
  std::string segment;
  Pose X_segment_sensor;
  SourceRef at;
};

struct LockSpec {
  std::string joint;
  int axis = 1;  // 1, 2, 3 as in files
  double stiffness = 1e7;
  std::string mode = "soft";
  double t_begin_s = -std::numeric_limits<double>::infinity();
  double t_end_s = std::numeric_limits<double>::infinity();
  double angle_rad = 0.0;
  SourceRef at;
};

struct ModelSpec {
  std::string name;
  std::vector<SegmentSpec> segments;
  std::vector<JointSpec> joints;
  std::vector<SensorSpec> sensors;
  std::vector<LockSpec> locks;
  SourceRef at;
};

// Validates and builds. Errors: unknown parent/child segment, cycle, a segment with two
// parents, no root or several roots, duplicate names, sensor on an unknown segment,
// non-orthonormal rotation, zero or negative length, unknown joint type, sensor kind,
// lock axis or lock mode.
Model BuildModel(const ModelSpec& spec);

// The spec a model was built from (round trip: BuildModel(ToSpec(m)) equals m).
ModelSpec ToSpec(const Model& model);

// A copy of `model` with segment lengths changed: every point fixed on that segment
// (child joint frames, sensors) is scaled about the segment origin by new/old length.
Model ScaleSegments(const Model& model, const std::vector<std::pair<std::string, double>>& lengths_m);

// A copy of `model` with its sensors replaced, or with locks added.
Model WithSensors(const Model& model, const std::vector<SensorSpec>& sensors);
Model WithLocks(const Model& model, const std::vector<LockSpec>& locks);

}  // namespace kinefit
