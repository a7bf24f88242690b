// OpenSim models (.osim) read into a kinefit ModelSpec.
//
// Format versions 4.x (Version ≥ 40000: a JointSet, PhysicalOffsetFrames, socket paths)
// and the older layouts (20303, 30000: each joint nested in its child body, with
// parent_body, location_in_parent, orientation_in_parent, location, orientation) give the
// same spec for the same model. Bodies become segments (ground excluded), joints keep
// their type, frames and coordinates, CoordinateCouplerConstraints become couplers and
// markers position sensors. Muscles, forces, geometry, probes, controllers and contact
// are not kinematics: they are ignored with one warning. A joint or constraint type
// kinefit does not support is an InputError naming the element and its line.
// docs/opensim.md describes the semantics and their sources.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "kinefit/model/model_spec.h"
#include "kinefit/model/model.h"

namespace kinefit::opensim {

// OpenSim's Coordinate::MotionType, as OpenSim derives it from the joint (not from the
// file's motion_type): rotational coordinates are written in degrees in .mot files,
// translational and coupled ones as they are.
enum class MotionType { kRotational, kTranslational, kCoupled };
std::string_view ToString(MotionType m);

struct OsimCoordinate {
  std::string name;
  std::string joint;
  MotionType motion = MotionType::kRotational;
};

// A PhysicalOffsetFrame of the model, resolved to the body it is fixed to: joint frames,
// and the frames OpenSense's IMU placer adds (pelvis_imu, ...; issue 19 attaches
// orientation sensors to them by name).
struct OsimFrame {
  std::string name;
  std::string path;  // component path, e.g. /bodyset/pelvis/pelvis_imu
  std::string body;  // "ground" for frames on ground
  Pose X_body_frame;
  int line = 0;
};

struct OsimModel {
  ModelSpec spec;
  std::string file;
  int version = 0;  // the OpenSimDocument Version attribute (e.g. 40000, 30000, 20303)
  // Gravity in ground (m/s²) and the world's up axis, −gravity/|gravity| (OpenSim: +y).
  Vec3 gravity{0.0, -9.80665, 0.0};
  Vec3 up{0.0, 1.0, 0.0};
  // OpenSim's CoordinateSet order (joints in file order, each joint's coordinates in
  // OpenSim's order: a FreeJoint's rotations before its translations, unlike kinefit's
  // spec): the column order of OpenSim's .mot files.
  std::vector<OsimCoordinate> coordinates;
  // Per spec.sensors entry: the marker's <fixed> flag (used by marker placement).
  std::vector<bool> marker_fixed;
  // Every PhysicalOffsetFrame, in file order.
  std::vector<OsimFrame> frames;
  // What the reader skipped: one line for the non-kinematic parts, one per constraint
  // that is not enforced, marker on ground, coordinate that drives no axis, and unused
  // frame that does not resolve.
  std::vector<std::string> warnings;

  const OsimCoordinate* FindCoordinate(std::string_view name) const;
  const OsimFrame* FindFrame(std::string_view name) const;  // by name; the first of that name
};

// Reads a .osim file. Throws InputError("FILE:LINE: ...") for malformed XML, an
// unsupported joint, constraint or function type, an unresolvable frame, or a value that
// is not a number.
OsimModel ReadOsim(const std::string& path);
// Same, from text in memory; `name_for_errors` stands for the file in messages.
OsimModel ParseOsim(std::string text, const std::string& name_for_errors);

// The one model loader of the CLI: a .osim file through ReadOsim (its markers as sensors,
// unless `sensors` names a set), anything else through kinefit's LoadModel (built-in
// names and model files). Warnings of the .osim reader go to `warnings` when given.
Model LoadAnyModel(const std::string& model, const std::string& sensors = "", std::vector<std::string>* warnings = nullptr);

}  // namespace kinefit::opensim
