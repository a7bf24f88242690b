// OpenSim tool setups: InverseKinematicsTool (Setup_IK.xml), and OpenSense's
// IMUInverseKinematicsTool and IMUPlacer. Plain values; paths are resolved as OpenSim
// resolves them (relative to the setup file's folder). An element the tool does not have
// is an InputError naming it and its line: a misspelt field must not be silently dropped.
#pragma once

#include <array>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "kinefit/math/types.h"

namespace kinefit::opensim {

struct IkMarkerTask {
  std::string name;
  bool apply = true;
  double weight = 1.0;
  int line = 0;
};

enum class CoordinateValueType { kDefaultValue, kManualValue, kFromFile };

struct IkCoordinateTask {
  std::string name;
  bool apply = true;
  double weight = 1.0;
  CoordinateValueType value_type = CoordinateValueType::kDefaultValue;
  // manual_value: the target as written (OpenSim hands it to the solver unconverted,
  // i.e. radians or metres).
  double value = 0.0;
  int line = 0;
};

// What OpenSim's IK tools share (InverseKinematicsToolBase).
struct IkToolSetup {
  std::string file;
  std::string name;  // the tool's name attribute: prefix of the error files
  std::filesystem::path model_file;  // empty: not given
  double t_begin_s = -std::numeric_limits<double>::infinity();
  double t_end_s = std::numeric_limits<double>::infinity();
  double accuracy = 1e-5;
  double constraint_weight = std::numeric_limits<double>::infinity();  // OpenSim: infinite = exact
  std::filesystem::path output_motion_file;
  bool report_errors = true;
  std::filesystem::path results_directory;  // default: the setup's folder
  // The line of each field given (model_file → 12), for "file not found" messages.
  std::map<std::string, int, std::less<>> lines;
};

// Command-line values that replace a setup's fields (empty: keep the setup's): the model,
// the data (markers for IK, orientations for the IMU tools) and IK's time range.
struct ToolOverrides {
  std::filesystem::path model_file, data_file;
  std::optional<std::array<double, 2>> time_range_s;
};

struct IkSetup : IkToolSetup {
  std::filesystem::path marker_file, coordinate_file;  // empty: not given
  std::vector<IkMarkerTask> marker_tasks;
  std::vector<IkCoordinateTask> coordinate_tasks;
  bool report_marker_locations = false;
};

// Reads an InverseKinematicsTool setup. Throws InputError("FILE:LINE: ...").
IkSetup ReadIkSetup(const std::string& path);
IkSetup ParseIkSetup(std::string text, const std::string& path);  // `path` locates relative files

// One IMU's weight in OpenSense's IK (OrientationWeightSet).
struct OrientationWeight {
  std::string name;
  double weight = 1.0;
  int line = 0;
};

struct ImuIkSetup : IkToolSetup {
  std::filesystem::path orientations_file;
  // Space-fixed X-Y-Z Euler angles (rad) from the IMUs' world to OpenSim's ground.
  Vec3 sensor_to_opensim_rotations = Vec3::Zero();
  std::vector<OrientationWeight> orientation_weights;
};

struct ImuPlacerSetup {
  std::string file;
  std::string name;
  std::filesystem::path model_file, orientation_file_for_calibration, output_model_file;
  Vec3 sensor_to_opensim_rotations = Vec3::Zero();
  std::string base_imu_label;     // empty: no heading correction
  std::string base_heading_axis;  // x, -x, y, -y, z, -z or empty
};

ImuIkSetup ReadImuIkSetup(const std::string& path);
ImuIkSetup ParseImuIkSetup(std::string text, const std::string& path);
ImuPlacerSetup ReadImuPlacerSetup(const std::string& path);
ImuPlacerSetup ParseImuPlacerSetup(std::string text, const std::string& path);

// OpenSim weighs a model's coordinate couplers as a penalty at a finite constraint_weight;
// kinefit holds them exactly (OpenSim's infinite-weight limit). The note saying so, with
// the setup's line, for a finite weight on a model with `num_couplers` > 0; else empty.
std::optional<std::string> ConstraintWeightNote(const IkToolSetup& setup, std::size_t num_couplers);

}  // namespace kinefit::opensim
