// The files OpenSim's InverseKinematicsTool writes, as tables for io::WriteSto:
//   <output_motion_file>            "Coordinates", inDegrees=yes: time, then every
//                                   coordinate in the model's CoordinateSet order,
//                                   rotational ones in degrees, others as they are
//   <tool>_ik_marker_errors.sto     "Model Marker Errors from IK": total_squared_error,
//                                   marker_error_RMS, marker_error_max (m², m, m)
//   <tool>_ik_model_marker_locations.sto
//                                   "Model Marker Locations from IK": <marker>_tx/_ty/_tz
//                                   in ground (m)
// and OpenSense's IMUInverseKinematicsTool:
//   <tool>_orientationErrors.sto    "Orientation Errors from IK": per IMU the angle (rad)
//                                   between the model's and the measured orientation
// Pure formatting: the caller passes values in SI units (rad, m).
#pragma once

#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "kinefit/io/sto.h"
#include "kinefit/opensim/osim_model.h"

namespace kinefit::opensim {

// values_si: one row per time, one column per coordinate (radians or metres).
io::NumericTable IkMotionTable(std::span<const double> time_s, const std::vector<OsimCoordinate>& coordinates,
                               const Eigen::MatrixXd& values_si);

// squared_errors_m2: one row per time, one column per marker in use: |model − data|².
io::NumericTable IkMarkerErrorsTable(std::span<const double> time_s, const Eigen::MatrixXd& squared_errors_m2);

// locations_m: one row per time, 3 columns per marker (x, y, z in ground).
io::NumericTable IkMarkerLocationsTable(std::span<const double> time_s, const std::vector<std::string>& markers,
                                        const Eigen::MatrixXd& locations_m);

// errors_rad: one row per time, one column per IMU in `imus`.
io::NumericTable ImuOrientationErrorsTable(std::span<const double> time_s, const std::vector<std::string>& imus,
                                           const Eigen::MatrixXd& errors_rad);

// The inverse of IkMotionTable, for reading OpenSim's motions (.mot/.sto of coordinates):
// one column per `coordinates` entry in SI units, rotational columns converted from
// degrees when the table says inDegrees=yes (as SimbodyEngine::convertDegreesToRadians).
// A coordinate the table lacks is an InputError naming it and `file`.
Eigen::MatrixXd MotionToSi(const io::NumericTable& motion, const std::vector<OsimCoordinate>& coordinates,
                           const std::string& file);

// File names as OpenSim forms them from the tool's name.
std::string IkMarkerErrorsFileName(const std::string& tool_name);     // NAME_ik_marker_errors.sto
std::string IkMarkerLocationsFileName(const std::string& tool_name);  // NAME_ik_model_marker_locations.sto
std::string ImuOrientationErrorsFileName(const std::string& tool_name);  // NAME_orientationErrors.sto

}  // namespace kinefit::opensim
